//! The "log to rerun" row under the timeline: the toggle, file or viewer, and the `.rrd` path
//! or the viewer's address. In a build without the `rerun` feature the toggle is disabled and
//! its tooltip says how to build with it.

use std::path::PathBuf;

use eframe::egui;

use crate::app::command::Command;
use crate::app::state::{RerunSink, State};
use crate::log::{AVAILABLE, BUILD_HINT, DEFAULT_CONNECT_URL};

/// The text fields of the row (the state holds what was applied).
#[derive(Debug, Default)]
pub struct RerunPanel {
    path_text: Option<String>,
    address_text: Option<String>,
}

impl RerunPanel {
    /// Draws the row.
    pub fn ui(&mut self, ui: &mut egui::Ui, st: &State, cmds: &mut Vec<Command>) {
        let r = &st.rerun;
        ui.horizontal_wrapped(|ui| {
            let mut on = r.enabled;
            let toggle = ui
                .add_enabled(AVAILABLE, egui::Checkbox::new(&mut on, "log to rerun"))
                .on_hover_text(
                    "log the pattern, every fold step and the analysis of the last step, as \
                     `foldmat run --rerun` does; applies to the next fold",
                )
                .on_disabled_hover_text(format!(
                    "foldmat was built without the rerun feature: {BUILD_HINT}"
                ));
            if toggle.changed() {
                cmds.push(Command::SetRerunLogging(on));
            }
            ui.add_enabled_ui(AVAILABLE, |ui| {
                let mut sink = r.sink;
                ui.radio_value(&mut sink, RerunSink::File, "file");
                ui.radio_value(&mut sink, RerunSink::Viewer, "viewer");
                if sink != r.sink {
                    cmds.push(Command::SetRerunSink(sink));
                }
                match r.sink {
                    RerunSink::File => {
                        let default = r.file_path(st.pattern_path.as_deref(), &st.pattern.name);
                        let text = self.path_text.get_or_insert_with(|| {
                            r.path
                                .as_ref()
                                .map(|p| p.display().to_string())
                                .unwrap_or_default()
                        });
                        let edit = ui.add(
                            egui::TextEdit::singleline(text)
                                .hint_text(default.display().to_string())
                                .desired_width(300.0),
                        );
                        if edit.changed() {
                            let t = text.trim();
                            cmds.push(Command::SetRerunPath(
                                (!t.is_empty()).then(|| PathBuf::from(t)),
                            ));
                        }
                    }
                    RerunSink::Viewer => {
                        let text = self.address_text.get_or_insert_with(|| r.address.clone());
                        let edit = ui.add(
                            egui::TextEdit::singleline(text)
                                .hint_text(DEFAULT_CONNECT_URL)
                                .desired_width(300.0),
                        );
                        if edit.changed() {
                            cmds.push(Command::SetRerunAddress(text.clone()));
                        }
                    }
                }
            });
        });
    }
}
