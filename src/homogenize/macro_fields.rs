//! The six macro displacement fields of plate homogenization (DESIGN §6.3, paper Sec. 5.2).

use glam::DVec3;

/// Displacement of the unit macro strain `k` (0..6 in the order of s = (eps_xx, eps_yy,
/// gamma_xy, k_xx, k_yy, k_xy), DESIGN §2) at a point `r` measured from the cell centroid in
/// x, y and from the reference plane in z:
///
/// w = -(k_xx x^2 + k_yy y^2 + k_xy x y)/2,
/// u = (eps_xx x + gamma/2 y - z w_x, gamma/2 x + eps_yy y - z w_y, w).
///
/// This is paper Sec. 5.2 with Kirchhoff curvatures k = -(w_xx, w_yy, 2 w_xy) (eq. 14), so the
/// twist field carries the engineering factor and the signs agree with eq. 15.
pub fn macro_displacement(k: usize, r: DVec3) -> DVec3 {
    let (x, y, z) = (r.x, r.y, r.z);
    match k {
        0 => DVec3::new(x, 0.0, 0.0),
        1 => DVec3::new(0.0, y, 0.0),
        2 => DVec3::new(0.5 * y, 0.5 * x, 0.0),
        // w = -x^2/2: w_x = -x.
        3 => DVec3::new(z * x, 0.0, -0.5 * x * x),
        // w = -y^2/2: w_y = -y.
        4 => DVec3::new(0.0, z * y, -0.5 * y * y),
        // w = -x y/2: w_x = -y/2, w_y = -x/2.
        5 => DVec3::new(0.5 * z * y, 0.5 * z * x, -0.5 * x * y),
        _ => panic!("macro field index {k} out of 0..6"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Numerical strain of a field at a point on the plane z = 0 and curvature from w.
    fn strains(k: usize) -> [f64; 6] {
        let h = 1e-4;
        let p = DVec3::new(0.3, -0.2, 0.0);
        let u = |dx: f64, dy: f64| macro_displacement(k, p + DVec3::new(dx, dy, 0.0));
        let ux = (u(h, 0.0) - u(-h, 0.0)) / (2.0 * h);
        let uy = (u(0.0, h) - u(0.0, -h)) / (2.0 * h);
        let w = |dx: f64, dy: f64| u(dx, dy).z;
        let wxx = (w(h, 0.0) - 2.0 * w(0.0, 0.0) + w(-h, 0.0)) / (h * h);
        let wyy = (w(0.0, h) - 2.0 * w(0.0, 0.0) + w(0.0, -h)) / (h * h);
        let wxy = (w(h, h) - w(h, -h) - w(-h, h) + w(-h, -h)) / (4.0 * h * h);
        [ux.x, uy.y, ux.y + uy.x, -wxx, -wyy, -2.0 * wxy]
    }

    #[test]
    fn each_field_is_its_unit_strain() {
        for k in 0..6 {
            let s = strains(k);
            for (j, v) in s.iter().enumerate() {
                let want = if j == k { 1.0 } else { 0.0 };
                assert!((v - want).abs() < 1e-6, "field {k} strain {j} = {v}");
            }
        }
    }

    #[test]
    fn bending_fields_rotate_normals_with_the_slope() {
        // Kirchhoff kinematics: the in-plane displacement at height z is -z grad w.
        let r = DVec3::new(0.2, 0.1, 0.05);
        for k in 3..6 {
            let h = 1e-6;
            let w = |dx: f64, dy: f64| macro_displacement(k, DVec3::new(r.x + dx, r.y + dy, 0.0)).z;
            let wx = (w(h, 0.0) - w(-h, 0.0)) / (2.0 * h);
            let wy = (w(0.0, h) - w(0.0, -h)) / (2.0 * h);
            let u = macro_displacement(k, r);
            assert!(
                (u.x + r.z * wx).abs() < 1e-9 && (u.y + r.z * wy).abs() < 1e-9,
                "field {k}"
            );
        }
    }
}
