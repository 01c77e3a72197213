//! Load cases of a finite sheet as spatially averaged soft constraints on regions (paper
//! Sec. 6.4, DESIGN §8): the area-weighted mean position of a region (one component of it) is
//! pulled toward the rigid motion of that region prescribed by the load,
//!
//! ```text
//! E_c = (k_c / 2) (n . sum_i w_i x_i - n . T_f(m_ref))^2,   w_i = A_i / sum_j A_j,
//! ```
//!
//! with `A_i` the vertices' lumped rest areas, `m_ref` the region's mean at the unloaded
//! reference, `n` the constrained direction and `T_f` the region's rigid motion at load
//! fraction `f` (0 unloaded, 1 the full load). The same regions of the reference outline and
//! the same motions apply to the native tiles and to the homogenized plate; each model averages
//! its own vertices.
//!
//! The sheet frame: `d = (cos angle, sin angle, 0)` the load direction, `e = z x d`, `u`, `v`
//! reference coordinates along them from the outline's centre. The two *ends* are bands along
//! two opposite sides of the parallelogram outline: the pair of sides most nearly parallel to
//! the axis `e` (the pair the load direction crosses most squarely; `sides[0]` on a tie). With
//! `across` the other side, oriented toward +u, and `b` in \[0, 1\] the coordinate along it
//! (0 at the -u side), the ends are `b > 1 - region_fraction` and `b < region_fraction`: full
//! strips along the outline's sides, also on a non-rectangular outline (the tri-wing's 60 deg
//! rhombus), where the cuts `u > u_max - w` of the (u, v) bounding box would hold only the
//! acute corners. On a rectangle loaded along a side the two are the same. Each end is cut into
//! four patches (inner/outer half of the band in `b`, either side of its mean position along
//! the side), whose means are held along `d` and `z`. The lateral direction `e` is held only at
//! a small patch at the centre (`|u|, |v| < w/2`, `w = region_fraction (u_max - u_min)`), so
//! the ends may contract (Poisson) freely. Together these hold all six rigid motions.
//!
//! - `stretch:ANGLE:STRAIN`: the ends follow the uniform stretch `p + f strain u(p) d`.
//! - `bend:ANGLE:DEG`: the ends rotate about `e` (the bending axis, at ANGLE + 90 deg) by
//!   `+-f DEG/2`, placed on a circular arc of the centre line through the end bands' middles
//!   (`u_c+-`, the `u` of each band's centroid; the axis through it passes through the band's
//!   centroid), curvature `f DEG / (u_c+ - u_c-)`; positive DEG bends the ends toward -z
//!   (positive Kirchhoff curvature `k_dd = -w_dd` of DESIGN §2).
//! - `twist:DEG` (or `twist:ANGLE:DEG`): the ends rotate about `d` through their middles by
//!   `+-f DEG/2` (the +u end by +DEG/2, right-handed about d).
//! - `pull-corner:LIFT`: the outline's four corners have their means held in x, y, z; the
//!   corner farthest along `d + e` (the (+u, +v) one) is lifted by `f LIFT size` along +z. A
//!   corner region is the parallelogram of sides `w` along the outline's two sides at that
//!   corner (a square on a rectangular outline), so it lies inside any parallelogram outline.

use std::fmt;
use std::str::FromStr;

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

use super::SheetError;

/// What a load does.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case", tag = "kind")]
pub enum LoadKind {
    /// Stretch along the load direction by `strain` \[-\] (negative: compress).
    Stretch {
        /// Engineering strain between the ends.
        strain: f64,
    },
    /// Bend: the ends rotated by `+-angle/2` about the axis at 90 deg to the load direction.
    Bend {
        /// Total rotation between the ends \[rad\].
        angle: f64,
    },
    /// Twist: the ends rotated by `+-angle/2` about the load direction.
    Twist {
        /// Total rotation between the ends \[rad\].
        angle: f64,
    },
    /// One corner lifted out of plane, the other three held.
    PullCorner {
        /// Lift over the sheet size \[-\].
        lift: f64,
    },
}

/// A load case: what, and along which in-plane direction.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LoadCase {
    /// What the load does.
    pub kind: LoadKind,
    /// Load direction d in the reference plane, from the x axis \[rad\].
    pub direction: f64,
}

impl FromStr for LoadCase {
    type Err = SheetError;

    /// Parses `stretch:ANGLE:STRAIN`, `bend:ANGLE:DEG`, `twist:DEG`, `twist:ANGLE:DEG` or
    /// `pull-corner:LIFT` (angles in degrees).
    fn from_str(s: &str) -> Result<Self, SheetError> {
        let bad = || SheetError::LoadSyntax {
            given: s.to_string(),
        };
        let parts: Vec<&str> = s.split(':').collect();
        let num = |t: &str| -> Result<f64, SheetError> {
            let v: f64 = t.trim().parse().map_err(|_| bad())?;
            if v.is_finite() { Ok(v) } else { Err(bad()) }
        };
        let (kind, direction) = match parts.as_slice() {
            ["stretch", a, e] => (LoadKind::Stretch { strain: num(e)? }, num(a)?),
            ["bend", a, d] => (
                LoadKind::Bend {
                    angle: num(d)?.to_radians(),
                },
                num(a)?,
            ),
            ["twist", d] => (
                LoadKind::Twist {
                    angle: num(d)?.to_radians(),
                },
                0.0,
            ),
            ["twist", a, d] => (
                LoadKind::Twist {
                    angle: num(d)?.to_radians(),
                },
                num(a)?,
            ),
            ["pull-corner", l] => (LoadKind::PullCorner { lift: num(l)? }, 0.0),
            _ => return Err(bad()),
        };
        let ok = match kind {
            LoadKind::Stretch { strain } => strain.abs() < 1.0,
            LoadKind::Bend { angle } | LoadKind::Twist { angle } => {
                angle.abs() <= std::f64::consts::PI
            }
            LoadKind::PullCorner { lift } => lift.abs() <= 1.0,
        };
        if !ok {
            return Err(SheetError::LoadRange {
                given: s.to_string(),
            });
        }
        Ok(Self {
            kind,
            direction: direction.to_radians(),
        })
    }
}

/// A number with at most 9 significant decimals, trailing zeros dropped (30, not
/// 29.999999999999996).
fn short(x: f64) -> String {
    let s = format!("{x:.9}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.into() }
}

impl fmt::Display for LoadCase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let a = short(self.direction.to_degrees());
        match self.kind {
            LoadKind::Stretch { strain } => write!(f, "stretch:{a}:{}", short(strain)),
            LoadKind::Bend { angle } => write!(f, "bend:{a}:{}", short(angle.to_degrees())),
            LoadKind::Twist { angle } => write!(f, "twist:{a}:{}", short(angle.to_degrees())),
            LoadKind::PullCorner { lift } => write!(f, "pull-corner:{}", short(lift)),
        }
    }
}

/// The reference frame of a load on an outline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SheetFrame {
    /// Centre of the outline, on the reference plane \[m\].
    pub centre: DVec3,
    /// Load direction (level, unit).
    pub d: DVec3,
    /// `z x d`.
    pub e: DVec3,
    /// Range of `u` over the outline \[m\].
    pub u: [f64; 2],
    /// Range of `v` over the outline \[m\].
    pub v: [f64; 2],
    /// Width `w` of the centre patch and the pull-corner regions, `region_fraction (u_max - u_min)` \[m\].
    pub width: f64,
    /// Sheet size: the longer side of the outline \[m\].
    pub size: f64,
    /// The outline's corners `origin`, `origin + sides[0]`, `origin + sides[0] + sides[1]`,
    /// `origin + sides[1]` \[m\].
    pub corners: [DVec3; 4],
    /// The outline side the end bands run along \[m\].
    pub along: DVec3,
    /// The other side, oriented toward +u (`across . d >= 0`): the end bands lie across it \[m\].
    pub across: DVec3,
    /// Width of an end band over `across`'s length \[-\].
    pub fraction: f64,
}

impl SheetFrame {
    /// The frame of a parallelogram outline `origin + [0,1] sides[0] + [0,1] sides[1]` for a
    /// load direction \[rad\] and region fraction.
    pub fn new(origin: DVec3, sides: [DVec3; 2], direction: f64, region_fraction: f64) -> Self {
        let centre = origin + 0.5 * (sides[0] + sides[1]);
        let d = DVec3::new(direction.cos(), direction.sin(), 0.0);
        let e = DVec3::Z.cross(d);
        let corners = [
            origin,
            origin + sides[0],
            origin + sides[0] + sides[1],
            origin + sides[1],
        ];
        let range = |axis: DVec3| {
            corners
                .iter()
                .fold([f64::INFINITY, f64::NEG_INFINITY], |r, p| {
                    let t = (*p - centre).dot(axis);
                    [r[0].min(t), r[1].max(t)]
                })
        };
        let u = range(d);
        let v = range(e);
        // The ends run along the side most nearly parallel to the axis e.
        let cos_e = |s: DVec3| s.normalize_or_zero().dot(e).abs();
        let (along, across) = if cos_e(sides[0]) >= cos_e(sides[1]) - 1e-12 {
            (sides[0], sides[1])
        } else {
            (sides[1], sides[0])
        };
        let across = if across.dot(d) < 0.0 { -across } else { across };
        Self {
            centre,
            d,
            e,
            u,
            v,
            width: region_fraction * (u[1] - u[0]),
            size: sides[0].length().max(sides[1].length()),
            corners,
            along,
            across,
            fraction: region_fraction,
        }
    }

    /// The end-band coordinates `(b, a)` of a point: `b` along [`Self::across`] (0 at the -u
    /// side, 1 at the +u side), `a` along [`Self::along`], both in \[0, 1\] on the outline.
    pub fn band_coordinates(&self, p: DVec3) -> (f64, f64) {
        let (al, ac) = (self.along.truncate(), self.across.truncate());
        let q = (p - self.centre).truncate() + 0.5 * (al + ac);
        let det = al.perp_dot(ac);
        if det == 0.0 {
            return (0.5, 0.5);
        }
        (al.perp_dot(q) / det, q.perp_dot(ac) / det)
    }

    /// `u` of the two end bands' centroids, (minus end, plus end) \[m\].
    pub fn end_middles(&self) -> [f64; 2] {
        let half = (0.5 - 0.5 * self.fraction) * self.across.dot(self.d);
        [-half, half]
    }
}

/// Which rigid motion a constrained region follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// An end band: +1 the +u end, -1 the -u end.
    End(i8),
    /// Held in place.
    Fixed,
    /// Lifted (pull-corner).
    Lifted,
}

/// One averaged soft constraint: `n . sum_i w_i x_i` toward `n . T_f(m_ref)`.
#[derive(Clone, Debug)]
pub struct Constraint {
    /// Vertices averaged.
    pub vertices: Vec<u32>,
    /// Their weights (sum 1).
    pub weights: Vec<f64>,
    /// Constrained direction (unit).
    pub dir: DVec3,
    /// The region's mean at the reference \[m\].
    pub reference_mean: DVec3,
    /// Its motion.
    pub anchor: Anchor,
}

/// The constraints of `load` on a model with reference `positions` and vertex `weights`
/// (lumped areas); a patch of more than `max_patch` vertices averages an evenly spread subset
/// of `max_patch` of them (keeping the Hessian's dense blocks small).
///
/// Fails with [`SheetError::EmptyRegion`] when a region holds no vertex (a sheet too coarse
/// for the region fraction).
pub fn constraints(
    load: &LoadCase,
    frame: &SheetFrame,
    positions: &[DVec3],
    weights: &[f64],
    max_patch: usize,
) -> Result<Vec<Constraint>, SheetError> {
    let uv = |p: DVec3| {
        (
            (p - frame.centre).dot(frame.d),
            (p - frame.centre).dot(frame.e),
        )
    };
    let w = frame.width;
    let select =
        |name: &'static str, pred: &dyn Fn(f64, f64) -> bool| -> Result<Vec<u32>, SheetError> {
            let mut v: Vec<u32> = (0..positions.len() as u32)
                .filter(|&i| {
                    let (a, b) = uv(positions[i as usize]);
                    pred(a, b)
                })
                .collect();
            if v.is_empty() {
                return Err(SheetError::EmptyRegion { region: name });
            }
            if v.len() > max_patch.max(1) {
                let stride = v.len() as f64 / max_patch.max(1) as f64;
                v = (0..max_patch.max(1))
                    .map(|k| v[(k as f64 * stride) as usize])
                    .collect();
            }
            Ok(v)
        };
    let make = |vertices: Vec<u32>, dir: DVec3, anchor: Anchor| {
        let total: f64 = vertices.iter().map(|&i| weights[i as usize]).sum();
        let ws: Vec<f64> = vertices
            .iter()
            .map(|&i| weights[i as usize] / total)
            .collect();
        let reference_mean = vertices
            .iter()
            .zip(&ws)
            .map(|(&i, &wi)| wi * positions[i as usize])
            .sum();
        Constraint {
            vertices,
            weights: ws,
            dir,
            reference_mean,
            anchor,
        }
    };
    let mut out = Vec::new();
    match load.kind {
        LoadKind::PullCorner { .. } => {
            // Each corner's region: the parallelogram of sides w along the outline's two sides
            // from that corner (the corners of the (u, v) bounding box lie outside a
            // non-rectangular outline).
            let c = &frame.corners;
            let sides = [c[1] - c[0], c[3] - c[0]];
            let det = sides[0].truncate().perp_dot(sides[1].truncate());
            // Parallelogram coordinates (s, t) in [0, 1]^2 of a point.
            let st = |p: DVec3| {
                let q = (p - c[0]).truncate();
                (
                    q.perp_dot(sides[1].truncate()) / det,
                    sides[0].truncate().perp_dot(q) / det,
                )
            };
            let (ws, wt) = (
                w / sides[0].length().max(f64::MIN_POSITIVE),
                w / sides[1].length().max(f64::MIN_POSITIVE),
            );
            let lifted = (0..4)
                .max_by(|&i, &j| {
                    let key = |k: usize| (c[k] - frame.centre).dot(frame.d + frame.e);
                    key(i).total_cmp(&key(j))
                })
                .unwrap_or(2);
            for (k, (cs, ct)) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]
                .into_iter()
                .enumerate()
            {
                let region = select("corner", &|a, b| {
                    let (s, t) = st(frame.centre + a * frame.d + b * frame.e);
                    (s - cs).abs() < ws && (t - ct).abs() < wt
                })?;
                let anchor = if k == lifted {
                    Anchor::Lifted
                } else {
                    Anchor::Fixed
                };
                for dir in [DVec3::X, DVec3::Y, DVec3::Z] {
                    out.push(make(region.clone(), dir, anchor));
                }
            }
        }
        _ => {
            let f = frame.fraction;
            // A point's band coordinates from its (u, v).
            let ba =
                |u: f64, v: f64| frame.band_coordinates(frame.centre + u * frame.d + v * frame.e);
            for sign in [1i8, -1] {
                let (lo, hi) = if sign > 0 {
                    (1.0 - f, f64::INFINITY)
                } else {
                    (f64::NEG_INFINITY, f)
                };
                let mid = if sign > 0 { 1.0 - 0.5 * f } else { 0.5 * f };
                // The band's mean position along the side splits it into two sides.
                let band: Vec<usize> = (0..positions.len())
                    .filter(|&i| {
                        let b = frame.band_coordinates(positions[i]).0;
                        b > lo && b < hi
                    })
                    .collect();
                let total: f64 = band.iter().map(|&i| weights[i]).sum();
                if band.is_empty() || !(total > 0.0) {
                    return Err(SheetError::EmptyRegion { region: "end" });
                }
                let amid = band
                    .iter()
                    .map(|&i| weights[i] * frame.band_coordinates(positions[i]).1)
                    .sum::<f64>()
                    / total;
                for inner in [true, false] {
                    for upper in [true, false] {
                        let region = select("end patch", &|u, v| {
                            let (b, a) = ba(u, v);
                            b > lo
                                && b < hi
                                && ((b < mid) == (inner == (sign > 0)))
                                && ((a > amid) == upper)
                        })?;
                        out.push(make(region.clone(), frame.d, Anchor::End(sign)));
                        out.push(make(region, DVec3::Z, Anchor::End(sign)));
                    }
                }
            }
            let centre = select("centre", &|a, b| a.abs() < 0.5 * w && b.abs() < 0.5 * w)?;
            out.push(make(centre, frame.e, Anchor::Fixed));
        }
    }
    Ok(out)
}

/// Where a point `p` of a region with `anchor` goes at load fraction `f` (the rigid motion of
/// the module docs; the uniform stretch for `stretch`).
pub fn transform(load: &LoadCase, frame: &SheetFrame, anchor: Anchor, f: f64, p: DVec3) -> DVec3 {
    match anchor {
        Anchor::Fixed => p,
        Anchor::Lifted => match load.kind {
            LoadKind::PullCorner { lift } => p + f * lift * frame.size * DVec3::Z,
            _ => p,
        },
        Anchor::End(sign) => {
            let [um, up] = frame.end_middles();
            let uc = if sign > 0 { up } else { um };
            let p0 = frame.centre + uc * frame.d;
            match load.kind {
                LoadKind::Stretch { strain } => {
                    p + f * strain * (p - frame.centre).dot(frame.d) * frame.d
                }
                LoadKind::Bend { angle } => {
                    let kappa = f * angle / (up - um);
                    let beta = kappa * uc;
                    // sin(beta)/kappa and (1 - cos beta)/kappa, with their limits at kappa = 0.
                    let (s, c) = if kappa.abs() < 1e-12 / uc.abs().max(1e-300) {
                        (uc, 0.5 * kappa * uc * uc)
                    } else {
                        (beta.sin() / kappa, (1.0 - beta.cos()) / kappa)
                    };
                    let p1 = frame.centre + s * frame.d - c * DVec3::Z;
                    DQuat::from_axis_angle(frame.e, beta) * (p - p0) + p1
                }
                LoadKind::Twist { angle } => {
                    let gamma = f * angle * 0.5 * sign as f64;
                    DQuat::from_axis_angle(frame.d, gamma) * (p - p0) + p0
                }
                LoadKind::PullCorner { .. } => p,
            }
        }
    }
}
