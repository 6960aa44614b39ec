//! Load-time range checks of the `[calibration]` section
//! ([`CalibrationParams`], defined by the planner in `crate::calibrate`):
//! they live with the other sections' checks so that the scenario layer
//! depends on the planner's types and never the other way round.

use crate::calibrate::*;

use super::validate::{Bound, Checker};

impl CalibrationParams {
    /// Range checks of `[calibration]`, at load (so that `check` and
    /// `calibrate` agree, and nothing reaches the planner unchecked).
    pub(crate) fn check(&self, c: &mut Checker) {
        use super::EARTH_GRAVITY_MPS2;
        let f = |name: &str| format!("calibration.{name}");
        if let Some(g) = self.target_gravity_mps2 {
            c.interval(
                &f("target_gravity_mps2"),
                g,
                (0.0, Bound::Closed),
                (EARTH_GRAVITY_MPS2, Bound::Open),
                "m/s²",
            );
        }
        if let Some(v) = self.measured_offload_n {
            c.open_closed(
                &f("measured_offload_n"),
                v,
                0.0,
                MAX_CALIBRATION_FORCE_N,
                "N",
            );
        }
        c.max_len(
            &f("allowed_coil_counts"),
            self.allowed_coil_counts.len(),
            MAX_COIL_CHOICES,
        );
        for (i, &n) in self.allowed_coil_counts.iter().enumerate() {
            c.closed_int(
                &f(&format!("allowed_coil_counts[{i}]")),
                u64::from(n),
                1,
                u64::from(MAX_COILS),
                "coils",
            );
        }
        if let Some(links) = &self.removable_links {
            c.max_len(&f("removable_links"), links.len(), MAX_REMOVABLE_PARTS);
            let coils = self.allowed_coil_counts.len().max(1);
            let choices = coils.saturating_mul(1usize << links.len().min(MAX_REMOVABLE_PARTS));
            if links.len() <= MAX_REMOVABLE_PARTS && choices > MAX_PLAN_CHOICES {
                c.push(
                    f("removable_links"),
                    format!(
                        "{} links and {coils} coil counts make {choices} plans \
                         (2^links × coil counts); allowed at most {MAX_PLAN_CHOICES}",
                        links.len()
                    ),
                );
            }
            for (i, name) in links.iter().enumerate() {
                c.non_blank(&f(&format!("removable_links[{i}]")), name);
            }
        }
        c.max_len(
            &f("spring_catalogue"),
            self.spring_catalogue.len(),
            MAX_CATALOGUE_SPRINGS,
        );
        for (i, sp) in self.spring_catalogue.iter().enumerate() {
            let g = |name: &str| f(&format!("spring_catalogue[{i}].{name}"));
            if sp.name.trim().is_empty() {
                c.push(
                    g("name"),
                    "must not be empty; expected a name for the plan's actions",
                );
            }
            c.open_closed(
                &g("force_per_coil_n"),
                sp.force_per_coil_n,
                0.0,
                MAX_CALIBRATION_FORCE_N,
                "N",
            );
            c.closed_int(&g("count"), u64::from(sp.count), 1, 16, "coils");
            if let Some(p) = sp.price_each {
                c.closed(&g("price_each"), p, 0.0, 1e9, "(currency)");
            }
        }
        if let Some(m) = self.ballast_at_com_max_kg {
            c.closed(
                &f("ballast_at_com_max_kg"),
                m,
                0.0,
                MAX_CALIBRATION_MASS_KG,
                "kg",
            );
        }
        c.closed(
            &f("target_tolerance_n"),
            self.target_tolerance_n,
            0.0,
            MAX_CALIBRATION_FORCE_N,
            "N",
        );
        c.max_len(
            &f("ballast_mounts"),
            self.ballast_mounts.len(),
            MAX_BALLAST_MOUNTS,
        );
        for (i, m) in self.ballast_mounts.iter().enumerate() {
            let g = |name: &str| f(&format!("ballast_mounts[{i}].{name}"));
            if m.name.trim().is_empty() {
                c.push(
                    g("name"),
                    "must not be empty; expected a name for the plan's actions",
                );
            }
            c.closed(
                &g("max_mass_kg"),
                m.max_mass_kg,
                0.0,
                MAX_CALIBRATION_MASS_KG,
                "kg",
            );
            for (k, v) in m.position_in_base_m.iter().enumerate() {
                c.closed(
                    &g(&format!("position_in_base_m[{k}]")),
                    *v,
                    -MAX_BASE_COORDINATE_M,
                    MAX_BASE_COORDINATE_M,
                    "m",
                );
            }
        }
        c.closed(
            &f("sim_added_mass_max_kg"),
            self.sim_added_mass_max_kg,
            0.0,
            MAX_CALIBRATION_MASS_KG,
            "kg",
        );
        if let Some(m) = self.parasitic_mass_kg {
            c.closed(
                &f("parasitic_mass_kg"),
                m,
                0.0,
                MAX_CALIBRATION_MASS_KG,
                "kg",
            );
        }
        for (name, rect) in [
            ("attachment_region", &self.attachment_region),
            ("base_footprint", &self.base_footprint),
        ] {
            if let Some(r) = rect {
                check_rect(c, &f(name), r);
            }
        }
        c.closed(
            &f("attachment_region_half_size_m"),
            self.attachment_region_half_size_m,
            0.0,
            MAX_BASE_COORDINATE_M,
            "m",
        );
        let w = &self.weights;
        for (name, v) in [
            ("net_load_per_n2", w.net_load_per_n2),
            ("com_offset_per_m2", w.com_offset_per_m2),
            ("inertial_mass_per_kg2", w.inertial_mass_per_kg2),
        ] {
            let unit = match name {
                "net_load_per_n2" => "1/N²",
                "com_offset_per_m2" => "1/m²",
                _ => "1/kg²",
            };
            c.closed(&f(&format!("weights.{name}")), v, 0.0, MAX_WEIGHT, unit);
        }
        if let Some(t) = self.net_load_tolerance_n {
            c.closed(
                &f("net_load_tolerance_n"),
                t,
                0.0,
                MAX_CALIBRATION_FORCE_N,
                "N",
            );
        }
        if let Some(t) = self.com_offset_tolerance_m {
            c.closed(
                &f("com_offset_tolerance_m"),
                t,
                0.0,
                MAX_BASE_COORDINATE_M,
                "m",
            );
        }
    }
}

/// A rectangle's corners within ±[`MAX_BASE_COORDINATE_M`], min ≤ max.
fn check_rect(c: &mut Checker, field: &str, r: &BaseRect) {
    for (name, v) in [
        ("x_min_m", r.x_min_m),
        ("x_max_m", r.x_max_m),
        ("y_min_m", r.y_min_m),
        ("y_max_m", r.y_max_m),
    ] {
        c.closed(
            &format!("{field}.{name}"),
            v,
            -MAX_BASE_COORDINATE_M,
            MAX_BASE_COORDINATE_M,
            "m",
        );
    }
    for (lo_name, lo, hi_name, hi) in [
        ("x_min_m", r.x_min_m, "x_max_m", r.x_max_m),
        ("y_min_m", r.y_min_m, "y_max_m", r.y_max_m),
    ] {
        if lo.is_finite() && hi.is_finite() && lo > hi {
            c.push(
                format!("{field}.{hi_name}"),
                format!(
                    "value {hi} is out of range; allowed range [{lo}, {MAX_BASE_COORDINATE_M}] m \
                     (at least {lo_name})"
                ),
            );
        }
    }
}
