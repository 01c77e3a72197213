//! Live polar plots drawn with the painter: directional membrane and bending stiffness, both
//! Poisson ratios and the coupling eta of the shown step, the previous analysis faded, and
//! the symmetry classes and centrosymmetry as text.

use eframe::egui::{self, Color32, Pos2, Stroke};

use crate::analysis::Profiles;
use crate::analysis::symmetry::SymmetryClass;
use crate::app::worker::AnalysisKey;
use crate::app::{Command, Session};
use crate::homogenize::{PlasticReset, ResetCreaseModel};
use crate::shell::energy::BendingModel;

/// The crease model's name in the menu.
fn crease_name(m: ResetCreaseModel) -> &'static str {
    match m {
        ResetCreaseModel::Hinge => "physical hinge",
        ResetCreaseModel::Paper => "paper (mesh dependent)",
    }
}
use crate::pipeline::estimate::Quality;

const CURRENT: Color32 = Color32::from_rgb(0, 114, 178);
const PREVIOUS: Color32 = Color32::from_rgb(185, 185, 185);

type Select = fn(&Profiles) -> &[f64];

fn panels() -> [(&'static str, &'static str, Select, bool); 5] {
    [
        ("membrane stiffness", "N/m", |p| &p.k_mem, false),
        ("bending stiffness", "N m", |p| &p.k_bend, false),
        ("membrane Poisson ratio", "-", |p| &p.nu_mem, true),
        ("bending Poisson ratio", "-", |p| &p.nu_bend, true),
        ("coupling eta", "1/m", |p| &p.eta, true),
    ]
}

/// Largest finite |value|.
fn magnitude(v: &[f64]) -> f64 {
    v.iter()
        .filter(|x| x.is_finite())
        .fold(0.0, |m: f64, x| m.max(x.abs()))
}

/// The polar curve of |v(alpha)| as screen polylines, split where the sign changes; each piece
/// says whether it is negative (drawn dashed).
fn pieces(alpha: &[f64], v: &[f64], centre: Pos2, scale: f32) -> Vec<(Vec<Pos2>, bool)> {
    let mut out: Vec<(Vec<Pos2>, bool)> = Vec::new();
    let n = alpha.len().min(v.len());
    for i in 0..=n {
        let k = i % n.max(1);
        if n == 0 || !v[k].is_finite() {
            continue;
        }
        let a = alpha[k].to_radians() as f32;
        let r = v[k].abs() as f32 * scale;
        let p = centre + egui::vec2(r * a.cos(), -r * a.sin());
        let neg = v[k] < 0.0;
        match out.last_mut() {
            Some((pts, s)) if *s == neg => pts.push(p),
            _ => out.push((vec![p], neg)),
        }
    }
    out
}

fn draw_curve(painter: &egui::Painter, pts: &[Pos2], negative: bool, stroke: Stroke) {
    if negative {
        painter.extend(egui::Shape::dashed_line(pts, stroke, 4.0, 3.0));
    } else {
        painter.add(egui::Shape::line(pts.to_vec(), stroke));
    }
}

fn class_text(c: (SymmetryClass, Option<f64>)) -> String {
    let name = match c.0 {
        SymmetryClass::Isotropic => "isotropic",
        SymmetryClass::Tetragonal => "tetragonal",
        SymmetryClass::Orthotropic => "orthotropic",
        SymmetryClass::Anisotropic => "anisotropic",
    };
    match c.1 {
        Some(a) => format!("{name} (axis {a:.1} deg)"),
        None => name.to_string(),
    }
}

/// Draws the plots panel.
pub fn ui(ui: &mut egui::Ui, session: &Session, cmds: &mut Vec<Command>) {
    let shown = AnalysisKey {
        generation: session.state.mesh_generation,
        step: session.state.selected_step,
    };
    // The refined result replaces the preview of the step it refines.
    let refined = session.refined.as_ref().filter(|r| r.analysis.key == shown);
    let cur = refined
        .map(|r| &r.analysis)
        .or(session.analysis_current.as_ref());
    let prev = session.analysis_previous.as_ref();
    // Error bands of the stiffness plots: the estimate's relative error of A and of D.
    let band = refined
        .and_then(|r| r.estimate)
        .map(|e| (e.relative.a, e.relative.d));
    ui.horizontal(|ui| {
        ui.strong("Stiffness");
        if let Some(a) = cur {
            ui.label(format!(
                "step {} ({:.1} deg), {:.2} s",
                a.key.step, a.magnitude_deg, a.time_s
            ));
        }
        if session.state.selected_step != cur.map_or(usize::MAX, |a| a.key.step)
            || session.is_working()
        {
            ui.spinner();
        }
    });
    ui.horizontal(|ui| {
        ui.label("creases");
        let current = session.state.crease_model;
        egui::ComboBox::from_id_salt("crease-model")
            .selected_text(crease_name(current))
            .show_ui(ui, |ui| {
                for m in [ResetCreaseModel::Hinge, ResetCreaseModel::Paper] {
                    if ui.selectable_label(m == current, crease_name(m)).clicked() && m != current {
                        cmds.push(Command::SetCreaseModel(m));
                    }
                }
            });
        ui.label("bending");
        let current = session.state.bending;
        egui::ComboBox::from_id_salt("bending")
            .selected_text(current.name())
            .show_ui(ui, |ui| {
                for b in [BendingModel::Midedge, BendingModel::Paper] {
                    if ui.selectable_label(b == current, b.name()).clicked() && b != current {
                        cmds.push(Command::SetBending(b));
                    }
                }
            });
    });
    ui.horizontal(|ui| {
        ui.label("plastic reset");
        let current = session.state.plastic_reset;
        egui::ComboBox::from_id_salt("plastic-reset")
            .selected_text(current.name())
            .show_ui(ui, |ui| {
                for r in [
                    PlasticReset::Auto,
                    PlasticReset::CreasesOnly,
                    PlasticReset::Full,
                ] {
                    if ui.selectable_label(r == current, r.name()).clicked() && r != current {
                        cmds.push(Command::SetPlasticReset(r));
                    }
                }
            });
    });
    ui.horizontal(|ui| {
        ui.label("refine to");
        let current = session.state.quality;
        let name = |q: Option<Quality>| match q {
            None => "off (preview only)".to_string(),
            Some(q) => format!("{:.0} %", 100.0 * q.tolerance()),
        };
        egui::ComboBox::from_id_salt("quality")
            .selected_text(name(current))
            .show_ui(ui, |ui| {
                for q in [
                    None,
                    Some(Quality::Preview),
                    Some(Quality::Standard),
                    Some(Quality::Fine),
                ] {
                    if ui.selectable_label(q == current, name(q)).clicked() && q != current {
                        cmds.push(Command::SetQuality(q));
                    }
                }
            });
    });
    match (refined, &session.refine_status) {
        (Some(r), _) => {
            let e = r.estimate.map_or(f64::NAN, |e| e.relative.k);
            ui.colored_label(
                CURRENT,
                format!(
                    "refined: {} vertices, estimated error of K {:.1} %{} (bands: +-error of A, D)",
                    r.vertices,
                    100.0 * e,
                    match r.meets_tolerance {
                        Some(false) => ", target NOT met",
                        _ => "",
                    }
                ),
            );
        }
        (None, Some(s)) => {
            ui.label(format!(
                "preview ({} vertices); {s}",
                session.state.mesh_quality.map_or(0, |q| q.vertices)
            ));
        }
        (None, None) => {
            ui.label(format!(
                "preview ({} vertices, error not estimated)",
                session.state.mesh_quality.map_or(0, |q| q.vertices)
            ));
        }
    }
    if let Some(e) = &session.analysis_error {
        ui.colored_label(Color32::from_rgb(240, 90, 80), e);
    }
    let Some(a) = cur else {
        ui.label("computing ...");
        return;
    };
    let width = ui.available_width();
    let cols = if width > 520.0 { 3 } else { 2 };
    let size = (width / cols as f32 - 6.0).clamp(80.0, 260.0);
    egui::Grid::new("polar-grid")
        .spacing([4.0, 4.0])
        .show(ui, |ui| {
            for (i, (title, unit, sel, signed)) in panels().into_iter().enumerate() {
                let error = match (i, band) {
                    (0, Some((a, _))) => Some(a),
                    (1, Some((_, d))) => Some(d),
                    _ => None,
                };
                polar(
                    ui,
                    size,
                    title,
                    unit,
                    (sel(&a.profiles), error),
                    prev.map(|p| sel(&p.profiles)),
                    signed,
                );
                if i % cols == cols - 1 {
                    ui.end_row();
                }
            }
        });
    ui.add_space(4.0);
    ui.label(format!(
        "membrane A: {}   bending D: {}",
        class_text(a.membrane_symmetry),
        class_text(a.bending_symmetry)
    ));
    ui.label(format!(
        "coupling |B| / sqrt(|A||D|) = {:.2e}",
        a.coupling_ratio
    ));
    ui.label(match a.reset {
        (reset, false) => format!("plastic reset: {}", reset.name()),
        (reset, true) => format!(
            "plastic reset: {} (the facets keep stress after the creases-only reset)",
            reset.name()
        ),
    });
    match &a.centrosymmetry {
        Ok((d, yes)) => ui.label(format!(
            "centrosymmetry: d_avg / L = {d:.2e}: {}",
            if *yes {
                "centrosymmetric"
            } else {
                "not centrosymmetric"
            }
        )),
        Err(e) => ui.label(format!("centrosymmetry: {e}")),
    };
    if prev.is_some() {
        ui.horizontal(|ui| {
            ui.colored_label(CURRENT, "\u{2501} this step");
            ui.colored_label(PREVIOUS, "\u{2501} previous");
            ui.label("dashed: negative");
        });
    }
}

/// One polar plot; `cur` with its relative error band (drawn as faded curves at
/// (1 +- error) times the value), `prev` faded.
fn polar(
    ui: &mut egui::Ui,
    size: f32,
    title: &str,
    unit: &str,
    (cur, band): (&[f64], Option<f64>),
    prev: Option<&[f64]>,
    _signed: bool,
) {
    let (rect, _) = ui.allocate_exact_size(egui::vec2(size, size + 14.0), egui::Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, Color32::WHITE);
    painter.text(
        rect.center_top() + egui::vec2(0.0, 2.0),
        egui::Align2::CENTER_TOP,
        title,
        egui::FontId::proportional(11.5),
        Color32::from_gray(30),
    );
    let centre = rect.center() + egui::vec2(0.0, 8.0);
    let radius = size * 0.5 - 14.0;
    let mut max = magnitude(cur) * (1.0 + band.filter(|e| e.is_finite()).unwrap_or(0.0));
    if let Some(p) = prev {
        max = max.max(magnitude(p));
    }
    // Rings and axes.
    let grid = Stroke::new(0.7, Color32::from_gray(215));
    for k in 1..=3 {
        painter.circle_stroke(centre, radius * k as f32 / 3.0, grid);
    }
    for deg in [0.0f32, 45.0, 90.0, 135.0] {
        let (s, c) = deg.to_radians().sin_cos();
        let d = egui::vec2(c, -s) * radius;
        painter.line_segment([centre - d, centre + d], grid);
    }
    painter.text(
        centre + egui::vec2(radius + 2.0, 0.0),
        egui::Align2::LEFT_CENTER,
        "0\u{b0}",
        egui::FontId::proportional(9.0),
        Color32::from_gray(130),
    );
    painter.text(
        rect.left_bottom() + egui::vec2(3.0, -2.0),
        egui::Align2::LEFT_BOTTOM,
        format!("max {max:.3e} {unit}"),
        egui::FontId::proportional(9.5),
        Color32::from_gray(80),
    );
    if max <= 0.0 {
        painter.text(
            centre,
            egui::Align2::CENTER_CENTER,
            "0 everywhere",
            egui::FontId::proportional(10.0),
            Color32::from_gray(110),
        );
        return;
    }
    let scale = radius / max as f32;
    let alpha: Vec<f64> = (0..cur.len())
        .map(|i| i as f64 * 360.0 / cur.len() as f64)
        .collect();
    if let Some(p) = prev
        && p.len() == cur.len()
    {
        for (pts, neg) in pieces(&alpha, p, centre, scale) {
            draw_curve(&painter, &pts, neg, Stroke::new(1.2, PREVIOUS));
        }
    }
    if let Some(e) = band.filter(|e| e.is_finite()) {
        for f in [1.0 - e, 1.0 + e] {
            let v: Vec<f64> = cur.iter().map(|x| x * f).collect();
            for (pts, neg) in pieces(&alpha, &v, centre, scale) {
                draw_curve(
                    &painter,
                    &pts,
                    neg,
                    Stroke::new(1.0, CURRENT.gamma_multiply(0.45)),
                );
            }
        }
    }
    for (pts, neg) in pieces(&alpha, cur, centre, scale) {
        draw_curve(&painter, &pts, neg, Stroke::new(1.8, CURRENT));
    }
}
