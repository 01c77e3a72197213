//! The crease editor: the cell with its lattice handles, the creases in M/V colours with their
//! periodic copies faded around the cell, tools to add (straight or curved), delete, move and
//! toggle creases, snapping markers and the loader's validation message.

use eframe::egui::{self, Color32, Pos2, Rect, Sense, Stroke};
use glam::DVec2;

use crate::app::command::Command;
use crate::app::edit::{self, SnapKind};
use crate::app::state::{DragTarget, LatticeVector, State, Tool};
use crate::pattern::Assignment;

/// Pattern <-> screen transform (y up in the pattern, down on screen).
#[derive(Clone, Copy)]
struct Xf {
    origin: Pos2,
    scale: f32,
    min: DVec2,
}

impl Xf {
    fn fit(rect: Rect, st: &State) -> Self {
        let l = st.pattern.lattice;
        let corners = [DVec2::ZERO, l.a, l.b, l.a + l.b];
        let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for c in corners {
            lo = lo.min(c);
            hi = hi.max(c);
        }
        let margin = 0.3 * (hi - lo).max_element();
        let (lo, hi) = (lo - DVec2::splat(margin), hi + DVec2::splat(margin));
        let size = hi - lo;
        let scale = (rect.width() as f64 / size.x).min(rect.height() as f64 / size.y) as f32;
        let used = egui::vec2((size.x as f32) * scale, (size.y as f32) * scale);
        let origin = rect.center() - used / 2.0;
        Self {
            origin: origin + egui::vec2(0.0, used.y),
            scale,
            min: lo,
        }
    }

    fn to_screen(self, p: DVec2) -> Pos2 {
        let q = p - self.min;
        Pos2::new(
            self.origin.x + q.x as f32 * self.scale,
            self.origin.y - q.y as f32 * self.scale,
        )
    }

    fn to_pattern(self, s: Pos2) -> DVec2 {
        DVec2::new(
            ((s.x - self.origin.x) / self.scale) as f64,
            ((self.origin.y - s.y) / self.scale) as f64,
        ) + self.min
    }

    fn metres(self, px: f32) -> f64 {
        (px / self.scale) as f64
    }
}

/// Colour of an assignment.
pub fn assignment_color(a: Assignment) -> Color32 {
    let c = match a {
        Assignment::Mountain => crate::app::MOUNTAIN_RGB,
        Assignment::Valley => crate::app::VALLEY_RGB,
    };
    Color32::from_rgb(c[0], c[1], c[2])
}

/// The editor panel's transient state (the drag of a new crease).
#[derive(Default)]
pub struct EditorPanel {
    new_from: Option<DVec2>,
}

impl EditorPanel {
    /// Draws the editor and pushes the commands of this frame.
    pub fn ui(&mut self, ui: &mut egui::Ui, st: &State, cmds: &mut Vec<Command>) {
        self.toolbar(ui, st, cmds);
        let avail = ui.available_size();
        let h = (avail.y - 40.0).max(120.0);
        let (rect, resp) = ui.allocate_exact_size(egui::vec2(avail.x, h), Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 4.0, Color32::WHITE);
        let xf = Xf::fit(rect, st);
        let p = &st.pattern;
        let l = p.lattice;
        // Cell.
        let cell: Vec<Pos2> = [DVec2::ZERO, l.a, l.a + l.b, l.b]
            .iter()
            .map(|&c| xf.to_screen(c))
            .collect();
        painter.add(egui::Shape::convex_polygon(
            cell.clone(),
            Color32::from_rgb(246, 244, 238),
            Stroke::new(1.0, Color32::from_gray(150)),
        ));
        // Creases: periodic copies faded, then the originals.
        let scale = p.cell_scale();
        let polys: Vec<Vec<DVec2>> = p
            .creases
            .iter()
            .map(|c| edit::polyline(&c.curve, scale))
            .collect();
        if st.editor.show_copies {
            for off in edit::neighbour_offsets().filter(|o| *o != [0, 0]) {
                let t = l.offset(off);
                for (c, pl) in p.creases.iter().zip(&polys) {
                    let pts = pl.iter().map(|&q| xf.to_screen(q + t)).collect();
                    painter.add(egui::Shape::line(
                        pts,
                        Stroke::new(1.5, assignment_color(c.assignment).gamma_multiply(0.3)),
                    ));
                }
            }
        }
        for (i, (c, pl)) in p.creases.iter().zip(&polys).enumerate() {
            let selected = st.selected_crease == Some(i);
            let pts = pl.iter().map(|&q| xf.to_screen(q)).collect();
            let w = if selected { 4.0 } else { 2.5 };
            painter.add(egui::Shape::line(
                pts,
                Stroke::new(w, assignment_color(c.assignment)),
            ));
            for q in [c.curve.start(), c.curve.end()] {
                painter.circle_filled(xf.to_screen(q), 3.0, Color32::from_gray(60));
            }
            if selected {
                let cps = edit::control_points(&c.curve);
                if let crate::pattern::CreaseCurve::CubicBezier { .. } = c.curve {
                    for (a, b) in [(0, 1), (3, 2)] {
                        painter.line_segment(
                            [xf.to_screen(cps[a]), xf.to_screen(cps[b])],
                            Stroke::new(1.0, Color32::from_gray(120)),
                        );
                    }
                }
                for q in cps {
                    painter.circle_stroke(
                        xf.to_screen(q),
                        5.0,
                        Stroke::new(1.5, Color32::from_gray(30)),
                    );
                }
            }
        }
        // Lattice handles.
        let o = xf.to_screen(DVec2::ZERO);
        for (v, name) in [(l.a, "a"), (l.b, "b")] {
            let tip = xf.to_screen(v);
            painter.arrow(o, tip - o, Stroke::new(1.5, Color32::from_gray(70)));
            painter.circle_filled(tip, 5.0, Color32::from_gray(70));
            painter.text(
                tip + egui::vec2(8.0, -8.0),
                egui::Align2::LEFT_BOTTOM,
                name,
                egui::FontId::proportional(13.0),
                Color32::from_gray(40),
            );
        }
        // Interaction.
        let radius = xf.metres(st.editor.snap_radius_px);
        let pointer = resp
            .interact_pointer_pos()
            .or_else(|| resp.hover_pos())
            .map(|s| xf.to_pattern(s));
        let exclude = match st.drag {
            Some(DragTarget::Point(r)) => Some(r),
            _ => None,
        };
        let snapped = pointer.map(|q| {
            if st.editor.snap {
                edit::snap(p, q, radius, exclude)
            } else {
                (q, SnapKind::None)
            }
        });
        if let Some((q, kind)) = snapped
            && kind != SnapKind::None
            && st.editor.tool != Tool::Delete
        {
            painter.circle_stroke(xf.to_screen(q), 6.0, Stroke::new(2.0, Color32::BLACK));
            if let SnapKind::Boundary { matching } = kind {
                let m = xf.to_screen(matching);
                painter.rect_stroke(
                    Rect::from_center_size(m, egui::vec2(10.0, 10.0)),
                    0.0,
                    Stroke::new(1.5, Color32::BLACK),
                    egui::StrokeKind::Middle,
                );
            }
        }
        let hit_radius = xf.metres(7.0);
        match st.editor.tool {
            Tool::Select => {
                if resp.drag_started()
                    && let Some(q) = resp.interact_pointer_pos().map(|s| xf.to_pattern(s))
                {
                    if let Some(r) = edit::hit_point(p, q, hit_radius, st.selected_crease) {
                        cmds.push(Command::BeginDrag(DragTarget::Point(r)));
                    } else if (q - l.a).length() <= hit_radius {
                        cmds.push(Command::BeginDrag(DragTarget::Lattice(LatticeVector::A)));
                    } else if (q - l.b).length() <= hit_radius {
                        cmds.push(Command::BeginDrag(DragTarget::Lattice(LatticeVector::B)));
                    }
                }
                if resp.dragged()
                    && st.drag.is_some()
                    && let Some((q, _)) = snapped
                {
                    let q = match st.drag {
                        // Lattice tips snap to the raw pointer: lattice vectors are free.
                        Some(DragTarget::Lattice(_)) => pointer.unwrap_or(q),
                        _ => q,
                    };
                    cmds.push(Command::DragTo(q));
                }
                if resp.drag_stopped() && st.drag.is_some() {
                    cmds.push(Command::EndDrag);
                }
                if resp.clicked()
                    && let Some(q) = pointer
                {
                    match edit::hit_crease(p, q, hit_radius) {
                        Some(i) if st.selected_crease == Some(i) => {
                            cmds.push(Command::ToggleAssignment(i))
                        }
                        hit => cmds.push(Command::SelectCrease(hit)),
                    }
                }
            }
            Tool::AddSegment | Tool::AddBezier => {
                if resp.drag_started() {
                    self.new_from = snapped.map(|s| s.0);
                }
                if let (Some(a), Some((b, _))) = (self.new_from, snapped) {
                    painter.line_segment(
                        [xf.to_screen(a), xf.to_screen(b)],
                        Stroke::new(2.0, assignment_color(st.editor.new_assignment)),
                    );
                    if resp.drag_stopped() {
                        self.new_from = None;
                        if (b - a).length() > hit_radius {
                            cmds.push(Command::AddCrease(edit::new_crease(
                                a,
                                b,
                                st.editor.tool == Tool::AddBezier,
                                st.editor.new_assignment,
                            )));
                        }
                    }
                }
            }
            Tool::Delete => {
                if resp.clicked()
                    && let Some(i) = pointer.and_then(|q| edit::hit_crease(p, q, hit_radius))
                {
                    cmds.push(Command::DeleteCrease(i));
                }
            }
        }
        // Keys.
        ui.input(|i| {
            let cmd = i.modifiers.command;
            if cmd && i.key_pressed(egui::Key::Z) {
                cmds.push(if i.modifiers.shift {
                    Command::Redo
                } else {
                    Command::Undo
                });
            }
            if cmd && i.key_pressed(egui::Key::Y) {
                cmds.push(Command::Redo);
            }
            if let Some(s) = st.selected_crease {
                if i.key_pressed(egui::Key::Delete) {
                    cmds.push(Command::DeleteCrease(s));
                }
                if i.key_pressed(egui::Key::M) && !cmd {
                    cmds.push(Command::ToggleAssignment(s));
                }
            }
        });
        // Legend and validation.
        ui.horizontal(|ui| {
            ui.colored_label(assignment_color(Assignment::Mountain), "\u{2501} mountain");
            ui.colored_label(assignment_color(Assignment::Valley), "\u{2501} valley");
            ui.label(format!(
                "a = ({:.1}, {:.1}) mm, b = ({:.1}, {:.1}) mm, {} creases",
                l.a.x * 1e3,
                l.a.y * 1e3,
                l.b.x * 1e3,
                l.b.y * 1e3,
                p.creases.len()
            ));
        });
        match &st.validation {
            Some(v) => {
                ui.colored_label(Color32::from_rgb(240, 90, 80), v);
            }
            None => {
                if let Some(q) = st.mesh_quality {
                    ui.label(format!(
                        "valid; mesh {} vertices, {} triangles, min angle {:.1} deg",
                        q.vertices, q.triangles, q.min_angle_deg
                    ));
                }
            }
        }
    }

    fn toolbar(&mut self, ui: &mut egui::Ui, st: &State, cmds: &mut Vec<Command>) {
        ui.horizontal_wrapped(|ui| {
            for (t, name) in [
                (Tool::Select, "select / move"),
                (Tool::AddSegment, "+ straight"),
                (Tool::AddBezier, "+ curved"),
                (Tool::Delete, "delete"),
            ] {
                if ui.selectable_label(st.editor.tool == t, name).clicked() {
                    cmds.push(Command::SetTool(t));
                }
            }
            let a = st.editor.new_assignment;
            let next = match a {
                Assignment::Mountain => Assignment::Valley,
                Assignment::Valley => Assignment::Mountain,
            };
            let name = match a {
                Assignment::Mountain => "new: M",
                Assignment::Valley => "new: V",
            };
            if ui
                .button(egui::RichText::new(name).color(assignment_color(a)))
                .clicked()
            {
                cmds.push(Command::SetNewAssignment(next));
            }
            let mut snap = st.editor.snap;
            if ui.checkbox(&mut snap, "snap").changed() {
                cmds.push(Command::SetSnap(snap));
            }
            if ui
                .add_enabled(!st.history.undo.is_empty(), egui::Button::new("undo"))
                .clicked()
            {
                cmds.push(Command::Undo);
            }
            if ui
                .add_enabled(!st.history.redo.is_empty(), egui::Button::new("redo"))
                .clicked()
            {
                cmds.push(Command::Redo);
            }
            if let Some(s) = st.selected_crease
                && ui.button("flip M/V").clicked()
            {
                cmds.push(Command::ToggleAssignment(s));
            }
        });
    }
}
