//! Off-vertical error forces: what a tilted rope does to the offload.
//!
//! Closed forms (paper, eqs. for F_ε,z and F_ε,r), for a rope of tension `F`
//! from a guide exit at height `h` above the attachment and horizontal offset `r`:
//! `F_ε,z = F (1 − h / √(r² + h²))` (vertical shortfall) and
//! `F_ε,r = F r / √(r² + h²)` (horizontal disturbance).
//! The general form [`rope_force_on_attachment_n`] takes the actual rope
//! direction and is what the coupled simulation uses.

use nalgebra::Vector3;

/// Vertical error force `F_ε,z = F (1 − h / √(r² + h²))`, N (paper).
/// `force_n` ≥ 0, `height_m` > 0, `radius_m` ≥ 0; callers validate.
pub fn vertical_error_n(force_n: f64, height_m: f64, radius_m: f64) -> f64 {
    let rope_length_m = radius_m.hypot(height_m);
    // 1 − h/ℓ = (ℓ − h)/ℓ = r² / (ℓ (ℓ + h)): no cancellation at small r.
    force_n * radius_m * radius_m / (rope_length_m * (rope_length_m + height_m))
}

/// Radial (horizontal) error force `F_ε,r = F r / √(r² + h²)`, N (paper).
pub fn radial_error_n(force_n: f64, height_m: f64, radius_m: f64) -> f64 {
    force_n * radius_m / radius_m.hypot(height_m)
}

/// Force of a straight rope of tension `tension_n` on its attachment, N,
/// world frame: `F = T (p_exit − p_attach) / |p_exit − p_attach|`.
/// Zero when the two points coincide (no direction).
pub fn rope_force_on_attachment_n(
    tension_n: f64,
    attachment_world_m: &Vector3<f64>,
    exit_world_m: &Vector3<f64>,
) -> Vector3<f64> {
    let attach_to_exit = exit_world_m - attachment_world_m;
    let length_m = attach_to_exit.norm();
    if length_m > 0.0 {
        attach_to_exit * (tension_n / length_m)
    } else {
        Vector3::zeros()
    }
}

/// Angle of the rope from the vertical, rad, for a rope from the attachment
/// up to the exit: `atan2(r, Δz)`.
pub fn rope_angle_from_vertical_rad(
    attachment_world_m: &Vector3<f64>,
    exit_world_m: &Vector3<f64>,
) -> f64 {
    let d = exit_world_m - attachment_world_m;
    d.x.hypot(d.y).atan2(d.z)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn paper_bounds_at_r_015_h_19() {
        // Paper: r < 0.15 m at h = 1.9 m gives F_z < 0.37 N and F_r ≤ 9.27 N.
        // 9.27 N corresponds to F ≈ 117.8 N; the measured 117.2 N gives 9.22 N.
        let fz = vertical_error_n(117.2, 1.9, 0.15);
        let fr = radial_error_n(117.2, 1.9, 0.15);
        assert!(fz < 0.37, "{fz}");
        // Naive form of the same law, to check the cancellation-free rewrite.
        assert_relative_eq!(
            fz,
            117.2 * (1.0 - 1.9 / (0.15f64 * 0.15 + 1.9 * 1.9).sqrt()),
            epsilon = 1e-12
        );
        assert_relative_eq!(fz, 0.3635, epsilon = 1e-4);
        assert_relative_eq!(fr, 9.22, epsilon = 0.005);
        let f_for_927 = 9.27 / radial_error_n(1.0, 1.9, 0.15);
        assert_relative_eq!(f_for_927, 117.8, epsilon = 0.05);
    }

    #[test]
    fn closed_forms_match_vector_form_and_limits() {
        let attach = Vector3::new(0.3, -0.4, 0.2);
        let exit = Vector3::new(0.3 + 0.09, -0.4 + 0.12, 0.2 + 1.9); // r = 0.15
        let f = rope_force_on_attachment_n(117.2, &attach, &exit);
        assert_relative_eq!(f.norm(), 117.2, epsilon = 1e-9);
        assert_relative_eq!(
            117.2 - f.z,
            vertical_error_n(117.2, 1.9, 0.15),
            epsilon = 1e-9
        );
        assert_relative_eq!(
            f.xy().norm(),
            radial_error_n(117.2, 1.9, 0.15),
            epsilon = 1e-9
        );
        // Horizontal pull points from the attachment towards the exit.
        assert!(f.x > 0.0 && f.y > 0.0);
        assert_eq!(vertical_error_n(117.2, 1.9, 0.0), 0.0);
        assert_eq!(radial_error_n(117.2, 1.9, 0.0), 0.0);
        // Small-angle limits: F_z ≈ F r²/(2h²), F_r ≈ F r/h.
        assert_relative_eq!(
            vertical_error_n(100.0, 2.0, 1e-3),
            100.0 * 1e-6 / 8.0,
            max_relative = 1e-6
        );
        assert_relative_eq!(radial_error_n(100.0, 2.0, 1e-3), 0.05, epsilon = 1e-7);
        assert_relative_eq!(
            rope_angle_from_vertical_rad(&attach, &exit),
            (0.15f64 / 1.9).atan(),
            epsilon = 1e-12
        );
    }
}
