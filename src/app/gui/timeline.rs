//! The folding timeline: start / pause / single step / stop, target magnitude, the ranked crease
//! modes, a scrubber over the computed steps and the live readouts of the shown step.

use eframe::egui;

use crate::app::Session;
use crate::app::command::Command;
use crate::app::state::FoldStatus;

/// Frame timing shown beside the readouts.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameStats {
    /// Mean frame interval over the last second \[ms\].
    pub interval_ms: f64,
    /// Mean CPU time of the app's `ui` over the last second \[ms\].
    pub ui_ms: f64,
    /// Largest frame interval over the last second \[ms\].
    pub max_interval_ms: f64,
}

/// Draws the timeline.
pub fn ui(ui: &mut egui::Ui, session: &Session, frame: FrameStats, cmds: &mut Vec<Command>) {
    let st = &session.state;
    ui.horizontal_wrapped(|ui| {
        let can_fold = st.mesh.is_some();
        match st.fold_status {
            FoldStatus::Running => {
                if ui.button("pause").clicked() {
                    cmds.push(Command::PauseFold);
                }
            }
            FoldStatus::Paused => {
                if ui.button("\u{25b6} resume").clicked() {
                    cmds.push(Command::StartFold);
                }
            }
            FoldStatus::Idle => {
                if ui
                    .add_enabled(can_fold, egui::Button::new("\u{25b6} fold"))
                    .clicked()
                {
                    cmds.push(Command::StartFold);
                }
            }
        }
        if ui
            .add_enabled(can_fold, egui::Button::new("step \u{25b8}"))
            .clicked()
        {
            cmds.push(Command::StepFold);
        }
        if ui
            .add_enabled(
                st.fold_status != FoldStatus::Idle,
                egui::Button::new("\u{25a0} stop"),
            )
            .clicked()
        {
            cmds.push(Command::CancelFold);
        }
        ui.separator();
        ui.label("target");
        let mut m = st.fold.target_magnitude_deg;
        if ui
            .add(
                egui::DragValue::new(&mut m)
                    .range(1.0..=170.0)
                    .speed(0.5)
                    .suffix(" deg"),
            )
            .changed()
        {
            cmds.push(Command::SetTargetMagnitude(m));
        }
        ui.label("max steps");
        let mut n = st.fold.max_steps;
        if ui
            .add(egui::DragValue::new(&mut n).range(1..=2000))
            .changed()
        {
            cmds.push(Command::SetMaxSteps(n));
        }
        ui.separator();
        ui.label("mode");
        let label = |i: usize| -> String {
            st.modes.get(i).map_or(format!("{i}"), |m| {
                format!(
                    "{}: {}  agreement {:.3}  \u{3bb} {:.2e}",
                    m.rank,
                    crate::fold::modes::short_picture(&m.picture),
                    m.agreement,
                    m.eigenvalue
                )
            })
        };
        egui::ComboBox::from_id_salt("mode-picker")
            .selected_text(if st.modes.is_empty() {
                "computing ...".to_string()
            } else {
                label(st.selected_mode)
            })
            .width(330.0)
            .show_ui(ui, |ui| {
                for i in 0..st.modes.len() {
                    if ui
                        .selectable_label(i == st.selected_mode, label(i))
                        .clicked()
                    {
                        cmds.push(Command::SelectMode(i));
                    }
                }
            });
    });
    let len = st.trajectory.len();
    ui.horizontal(|ui| {
        ui.label("step");
        let mut s = st.selected_step;
        let max = len.saturating_sub(1);
        ui.spacing_mut().slider_width = (ui.available_width() - 260.0).max(100.0);
        if ui
            .add_enabled(len > 1, egui::Slider::new(&mut s, 0..=max))
            .changed()
        {
            cmds.push(Command::SelectStep(s));
        }
        let mut follow = st.follow_latest;
        if ui.checkbox(&mut follow, "follow newest").changed() {
            cmds.push(Command::SetFollowLatest(follow));
        }
        ui.label(format!("{len} steps computed"));
    });
    let step = st.trajectory.steps.get(st.selected_step);
    ui.horizontal_wrapped(|ui| {
        match step {
            Some(s) => {
                ui.monospace(format!(
                    "magnitude {:6.2} deg | membrane {:.3e} J | bending {:.3e} J | crease {:.3e} J | max strain {:.2e} | rms {:.2e} | Newton {} | step {:.3} s",
                    s.fold_magnitude_deg,
                    s.energy.membrane,
                    s.energy.bending,
                    s.energy.crease,
                    s.strain.max,
                    s.strain.rms,
                    s.newton_iterations,
                    s.time_s
                ));
            }
            None => {
                ui.monospace("flat: nothing folded yet");
            }
        }
        ui.separator();
        ui.monospace(format!(
            "frame {:.1} ms (max {:.0}), ui {:.1} ms",
            frame.interval_ms, frame.max_interval_ms, frame.ui_ms
        ));
    });
}
