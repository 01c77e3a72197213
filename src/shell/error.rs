//! Typed errors of the shell kernels (DESIGN §4).
//!
//! Rest data is validated once when it is built ([`ShellError::DegenerateRest`] and friends);
//! kernels report deformed states at which their derivatives do not exist
//! ([`ShellError::DegenerateHinge`]) and never hand back a non-finite number silently
//! ([`ShellError::NonFinite`]).

/// Problems with rest data or with a deformed state handed to a kernel.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum ShellError {
    /// A rest triangle has zero, negative (clockwise) or non-finite area, or is so thin that its
    /// area is below round-off of its edge lengths.
    #[error(
        "degenerate rest triangle: area {area:.3e} m^2 (must be positive and well above round-off)"
    )]
    DegenerateRest {
        /// Signed rest area \[m^2\].
        area: f64,
    },
    /// A rest edge has zero or non-finite length.
    #[error("degenerate rest edge: length {length:.3e} m")]
    DegenerateEdge {
        /// Rest edge length \[m\].
        length: f64,
    },
    /// A rest dihedral angle is not finite or lies outside (-pi, pi].
    #[error("rest angle {angle} rad is not a finite angle in (-pi, pi]")]
    BadRestAngle {
        /// The offending angle \[rad\].
        angle: f64,
    },
    /// A stiffness parameter is negative or not finite.
    #[error("stiffness {value:.3e} must be finite and non-negative")]
    BadStiffness {
        /// The offending value (units of the parameter).
        value: f64,
    },
    /// A deformed hinge has a collapsed edge or a collapsed triangle, so its dihedral angle
    /// (and its derivatives) are undefined.
    #[error(
        "degenerate deformed hinge: edge length {edge_length:.3e} m, triangle areas {area_a:.3e} and {area_b:.3e} m^2"
    )]
    DegenerateHinge {
        /// Current length of the shared edge \[m\].
        edge_length: f64,
        /// Current area of triangle A = (x0, x1, x2) \[m^2\].
        area_a: f64,
        /// Current area of triangle B = (x1, x0, x3) \[m^2\].
        area_b: f64,
    },
    /// The evaluation produced a non-finite value (non-finite input or overflow).
    #[error("kernel produced a non-finite {what} (non-finite input or overflow)")]
    NonFinite {
        /// Which output was non-finite: "energy", "gradient" or "hessian".
        what: &'static str,
    },
}

/// Checks an evaluation's requested outputs for finiteness.
pub(crate) fn check_finite<const N: usize>(
    eval: &super::LocalEval<N>,
    order: super::Order,
) -> Result<(), ShellError> {
    use super::Order;
    if !eval.energy.is_finite() {
        return Err(ShellError::NonFinite { what: "energy" });
    }
    if order >= Order::Gradient && !all_finite(&eval.gradient) {
        return Err(ShellError::NonFinite { what: "gradient" });
    }
    if order >= Order::Hessian && !all_finite(eval.hessian.as_flattened()) {
        return Err(ShellError::NonFinite { what: "hessian" });
    }
    Ok(())
}

/// Whether every value is finite, without a branch per value: `v * 0` is a signed zero for a
/// finite `v` and NaN otherwise, summed in four independent lanes (which vectorize).
fn all_finite(values: &[f64]) -> bool {
    let mut lanes = [0.0f64; 4];
    let mut chunks = values.chunks_exact(4);
    for c in &mut chunks {
        for k in 0..4 {
            lanes[k] += c[k] * 0.0;
        }
    }
    for (k, v) in chunks.remainder().iter().enumerate() {
        lanes[k] += v * 0.0;
    }
    lanes.iter().sum::<f64>() == 0.0
}

#[cfg(test)]
mod tests {
    use super::all_finite;

    /// Finite values of every size pass; one NaN or infinity anywhere (in a full lane group
    /// or the remainder) fails.
    #[test]
    fn all_finite_finds_a_non_finite_value_at_every_position() {
        let finite = [1.0, -0.0, 1e308, -1e308, 5e-324, 3.5, -2.0];
        assert!(all_finite(&finite));
        assert!(all_finite(&[]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            for at in 0..finite.len() {
                let mut v = finite;
                v[at] = bad;
                assert!(!all_finite(&v), "{bad} at {at}");
            }
        }
    }
}
