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
    if order >= Order::Gradient && !eval.gradient.iter().all(|g| g.is_finite()) {
        return Err(ShellError::NonFinite { what: "gradient" });
    }
    if order >= Order::Hessian && !eval.hessian.iter().flatten().all(|h| h.is_finite()) {
        return Err(ShellError::NonFinite { what: "hessian" });
    }
    Ok(())
}
