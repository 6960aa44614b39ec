//! Offload calibration planning on plain data (no robot model, no scenario).
//!
//! # Physics
//!
//! The robot of mass `m₀` hangs on a rope that pulls up with the offload force
//! `F` (springs in parallel, `F = n·f` for `n` coils of force `f`). Standing
//! still with the rope vertical, it presses on the ground with the
//! **net vertical load**
//!
//! ```text
//! L = m_r·g_E − F,            m_r = m₀ − Σ removed + Σ ballast,
//! ```
//!
//! and the **effective gravity** of the rig robot is `g_eff = L / m_r`. The
//! policy is trained on a simulation model of mass `m_s = m_s0 + Δm` at the
//! target gravity `g_t`, where `m_s0` is either the original robot
//! ([`SimModel::Original`], the paper's choice) or the robot as rigged
//! ([`SimModel::AsRigged`]) and `Δm` is the simulation-side compensation. The
//! **target vertical load** is the sim robot's weight `m_s·g_t`; the
//! **required offload** of the original robot is `m₀(g_E − g_t)`.
//!
//! Inertia is not weight: the passive system adds a parasitic mass `m_p`
//! (rope, coils, guide; about 1.5 kg in the paper) that the robot must
//! accelerate but that presses on nothing, so the rig robot's inertial mass is
//! `m_r + m_p` against the sim robot's `m_s`.
//!
//! # The optimisation
//!
//! Discrete choices — which removable parts to take off, how many coils to
//! fit — are enumerated in an outer loop. For each, the continuous variables
//! `x = [b₁ … b_k, Δm, a_x, a_y]` (ballast per mount in kg, sim added mass in
//! kg, rope attachment point in the base frame in m) solve the convex QP
//!
//! ```text
//! minimise    w_L·e_L² + w_c·|e_c|² + w_I·e_I² + ε·(Σ bᵢ² + Δm²)
//! subject to  0 ≤ bᵢ ≤ b_max,i,   |Δm| ≤ Δm_max (Δm = 0 if not allowed),
//!             a within the attachment region,
//!             optionally |e_L| ≤ tol_L and |e_c,x|, |e_c,y| ≤ tol_c,
//! ```
//!
//! with the residuals, all linear in `x`:
//!
//! - net-load error `e_L = m_r(b)·g_E − F − (m_s0(b) + Δm)·g_t` in N;
//! - CoM offset `e_c = (S + Σ bᵢ pᵢ − m̄·a) / m̄` in m, the horizontal first
//!   moment of the rig robot about the attachment point divided by a fixed
//!   mass `m̄` (`S` is the first moment of the robot after removals);
//! - inertial mismatch `e_I = m_r(b) + m_p − m_s0(b) − Δm` in kg;
//!
//! and `ε = 10⁻⁶` a tie-breaker that prefers the smallest intervention. In
//! clarabel's form (minimise ½xᵀPx + qᵀx s.t. Ax + s = b, s ∈ K) each term
//! contributes `P += 2w·jjᵀ`, `q += 2w·r₀·j` for a residual `jᵀx + r₀`.
//!
//! The true CoM offset `c(b) − a` has the mass `m_r(b)` in its denominator, a
//! ratio of affine functions and not convex. Fixing the divisor and the mass
//! that multiplies `a` at `m̄` makes the residual affine; an outer fixed-point
//! iteration `m̄ ← m_r(b*)` then converges (the map's slope is the ballast's
//! share of the total mass times its lever arm change, far below one) and at
//! the fixed point `e_c` equals the true offset exactly. Without ballast
//! mounts `m̄` is exact from the start and one solve suffices.

use super::qp::{QpProblem, QpSolution, QpStatus};
use serde::{Deserialize, Serialize};

/// Standard Earth gravity used by the paper, m/s² (the robot crate's one
/// definition).
pub use robot::EARTH_GRAVITY_MPS2;

/// Tie-breaker weight on the intervention sizes (kg⁻²), see the module doc.
const TIE_BREAK_PER_KG2: f64 = 1e-6;

/// A part that can be taken off the robot (the battery).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RemovablePart {
    /// Name used in actions (a link name for robot-model parts).
    pub name: String,
    /// Mass, kg; must be > 0.
    pub mass_kg: f64,
    /// Centre of mass of the part in the base frame, m.
    pub com_in_base_m: [f64; 3],
}

/// A point on the base where ballast may be fixed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallastMount {
    /// Name used in actions.
    pub name: String,
    /// Position of the ballast's centre of mass in the base frame, m.
    pub position_in_base_m: [f64; 3],
    /// Largest ballast this mount takes, kg; ≥ 0.
    pub max_mass_kg: f64,
}

/// The robot's mass budget as calibration sees it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MassBudget {
    /// Total mass of the robot as built, kg; > 0.
    pub total_mass_kg: f64,
    /// Whole-robot centre of mass in the base frame, m.
    pub com_in_base_m: [f64; 3],
    /// Parts that may be removed.
    pub removable_parts: Vec<RemovablePart>,
    /// Places where ballast may be added.
    pub ballast_mounts: Vec<BallastMount>,
}

/// Where the offload force comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpringSupply {
    /// Force of one coil (measured total / installed coils when measured), N; > 0.
    pub force_per_coil_n: f64,
    /// Coils fitted when the offload was measured; ≥ 1.
    pub installed_coils: u32,
    /// Coil counts the planner may choose; empty means "keep `installed_coils`".
    pub allowed_coil_counts: Vec<u32>,
    /// Other spring ratings on hand or for sale; the planner tries 1 to
    /// `count` coils of each in place of the installed ones.
    #[serde(default)]
    pub catalogue: Vec<CatalogueSpring>,
}

/// A spring rating the user has on hand or can buy
/// (`[[calibration.spring_catalogue]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CatalogueSpring {
    /// Name used in actions (a part number, a supplier's name).
    pub name: String,
    /// Force of one coil, N (a scale reading at the attachment, as
    /// `rig.spring.total_force_n`); > 0.
    pub force_per_coil_n: f64,
    /// How many coils of this rating are on hand or can be bought; ≥ 1.
    pub count: u32,
    /// Whether they are on hand (`true`, default: the plan says "fit") or
    /// must be bought (`false`: the plan says "buy").
    #[serde(default = "default_true")]
    pub on_hand: bool,
    /// Price of one coil, in the user's currency; reported with the plan.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub price_each: Option<f64>,
}

fn default_true() -> bool {
    true
}

/// One way to make the offload: `coils` coils of the installed rating
/// (`catalogue = None`) or of a catalogue entry.
#[derive(Debug, Clone, Copy)]
struct SpringOption<'a> {
    coils: u32,
    force_per_coil_n: f64,
    catalogue: Option<&'a CatalogueSpring>,
}

impl SpringSupply {
    /// The measured (or nominal) offload of the installed coils, N.
    pub fn installed_offload_n(&self) -> f64 {
        f64::from(self.installed_coils) * self.force_per_coil_n
    }
}

/// Which model the target-gravity simulation trains on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SimModel {
    /// The robot as built (all parts on, no ballast), plus `Δm`; the paper's choice.
    #[default]
    Original,
    /// The robot as rigged (parts removed, ballast added), plus `Δm`.
    AsRigged,
}

/// An axis-aligned rectangle in the base frame's x–y plane, m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BaseRect {
    /// Smallest x, m.
    pub x_min_m: f64,
    /// Largest x, m; ≥ `x_min_m`.
    pub x_max_m: f64,
    /// Smallest y, m.
    pub y_min_m: f64,
    /// Largest y, m; ≥ `y_min_m`.
    pub y_max_m: f64,
}

impl BaseRect {
    /// The point of the rectangle closest to `(x, y)`.
    pub fn clamp(&self, x: f64, y: f64) -> (f64, f64) {
        (
            x.clamp(self.x_min_m, self.x_max_m),
            y.clamp(self.y_min_m, self.y_max_m),
        )
    }

    /// True when `other` lies inside `self` (edges included, 1 µm slack).
    pub fn contains(&self, other: &BaseRect) -> bool {
        let tol = 1e-6;
        other.x_min_m >= self.x_min_m - tol
            && other.x_max_m <= self.x_max_m + tol
            && other.y_min_m >= self.y_min_m - tol
            && other.y_max_m <= self.y_max_m + tol
    }
}

/// Objective weights (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlanWeights {
    /// Weight on the squared net-load error, 1/N². Default 1. Range ≥ 0.
    pub net_load_per_n2: f64,
    /// Weight on the squared horizontal CoM offset, 1/m². Default 10⁴ (1 cm
    /// costs as much as 1 N). Range ≥ 0.
    pub com_offset_per_m2: f64,
    /// Weight on the squared inertial-mass mismatch, 1/kg². Default 0.1
    /// (1 kg costs as much as 0.3 N). Range ≥ 0.
    pub inertial_mass_per_kg2: f64,
}

impl Default for PlanWeights {
    fn default() -> Self {
        Self {
            net_load_per_n2: 1.0,
            com_offset_per_m2: 1e4,
            inertial_mass_per_kg2: 0.1,
        }
    }
}

/// Everything the planner needs, as plain validated numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationProblem {
    /// The robot's masses.
    pub budget: MassBudget,
    /// The springs.
    pub spring: SpringSupply,
    /// Gravity the rig works in, m/s².
    pub earth_gravity_mps2: f64,
    /// Gravity to emulate, m/s²; 0 ≤ g_t < g_E.
    pub target_gravity_mps2: f64,
    /// Whether the simulation model may be given extra mass.
    pub sim_compensation_allowed: bool,
    /// Largest |Δm| in the simulation, kg.
    pub sim_added_mass_max_kg: f64,
    /// Which model the simulation trains on.
    pub sim_model: SimModel,
    /// Inertial mass the passive system adds at the robot, kg.
    pub parasitic_mass_kg: f64,
    /// Where the rope may be tied on the base.
    pub attachment_region: BaseRect,
    /// Height of the attachment point in the base frame, m.
    pub attachment_z_m: f64,
    /// The base's footprint; the attachment region must lie inside it.
    pub base_footprint: BaseRect,
    /// Objective weights.
    pub weights: PlanWeights,
    /// Optional hard bound on |net-load error|, N.
    pub net_load_tolerance_n: Option<f64>,
    /// Optional hard bound on each horizontal CoM-offset component, m.
    pub com_offset_tolerance_m: Option<f64>,
    /// |Net-load error| within which the best plan counts as reaching the
    /// target, N (the report's `status`); ≥ 0.
    pub target_tolerance_n: f64,
    /// Defaults and assumptions the problem was built with, in words
    /// (printed before the plans).
    pub notes: Vec<String>,
}

/// Bad calibration input.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// A number outside its allowed range.
    #[error("calibration parameter `{name}` = {value} is out of range: must be {allowed}")]
    OutOfRange {
        /// Parameter name.
        name: String,
        /// Offending value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The target gravity is not below the rig's gravity.
    #[error(
        "target_gravity_mps2 = {target} must be below earth_gravity_mps2 = {earth}: an offload rig can only lower gravity"
    )]
    TargetGravityNotBelowEarth {
        /// Target gravity, m/s².
        target: f64,
        /// Earth gravity, m/s².
        earth: f64,
    },
    /// The attachment region sticks out of the base.
    #[error(
        "attachment region x [{rx0}, {rx1}] m, y [{ry0}, {ry1}] m lies outside the base footprint x [{bx0}, {bx1}] m, y [{by0}, {by1}] m"
    )]
    AttachmentOutsideBase {
        /// Region x min.
        rx0: f64,
        /// Region x max.
        rx1: f64,
        /// Region y min.
        ry0: f64,
        /// Region y max.
        ry1: f64,
        /// Base x min.
        bx0: f64,
        /// Base x max.
        bx1: f64,
        /// Base y min.
        by0: f64,
        /// Base y max.
        by1: f64,
    },
    /// A named item (part, link, mount) is unknown or duplicated.
    #[error("{0}")]
    Item(String),
}

fn check(name: &str, value: f64, ok: bool, allowed: &str) -> Result<(), PlanError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(PlanError::OutOfRange {
            name: name.into(),
            value,
            allowed: allowed.into(),
        })
    }
}

impl CalibrationProblem {
    /// Check every number; called by [`plan`] before any solve.
    pub fn validate(&self) -> Result<(), PlanError> {
        let b = &self.budget;
        check(
            "robot total_mass_kg",
            b.total_mass_kg,
            b.total_mass_kg > 0.0,
            "> 0 kg",
        )?;
        for v in b.com_in_base_m {
            check("robot com_in_base_m", v, true, "finite")?;
        }
        let mut removable_sum = 0.0;
        for p in &b.removable_parts {
            check(
                &format!("removable part `{}` mass_kg", p.name),
                p.mass_kg,
                p.mass_kg > 0.0,
                "> 0 kg",
            )?;
            for v in p.com_in_base_m {
                check(
                    &format!("removable part `{}` com_in_base_m", p.name),
                    v,
                    true,
                    "finite",
                )?;
            }
            removable_sum += p.mass_kg;
        }
        check(
            "sum of removable part masses",
            removable_sum,
            removable_sum < b.total_mass_kg,
            &format!("< the robot's total mass {} kg", b.total_mass_kg),
        )?;
        for m in &b.ballast_mounts {
            let n = format!("ballast mount `{}` max_mass_kg", m.name);
            check(&n, m.max_mass_kg, m.max_mass_kg >= 0.0, ">= 0 kg")?;
            for v in m.position_in_base_m {
                check(
                    &format!("ballast mount `{}` position_in_base_m", m.name),
                    v,
                    true,
                    "finite",
                )?;
            }
        }
        let s = &self.spring;
        check(
            "force_per_coil_n",
            s.force_per_coil_n,
            s.force_per_coil_n > 0.0,
            "> 0 N",
        )?;
        let ic = f64::from(s.installed_coils);
        check("installed coil count", ic, s.installed_coils >= 1, ">= 1")?;
        for &c in &s.allowed_coil_counts {
            check("allowed_coil_counts entry", f64::from(c), c >= 1, ">= 1")?;
        }
        for c in &s.catalogue {
            check(
                &format!("spring catalogue `{}` force_per_coil_n", c.name),
                c.force_per_coil_n,
                c.force_per_coil_n > 0.0,
                "> 0 N",
            )?;
            check(
                &format!("spring catalogue `{}` count", c.name),
                f64::from(c.count),
                c.count >= 1,
                ">= 1",
            )?;
            if let Some(p) = c.price_each {
                check(
                    &format!("spring catalogue `{}` price_each", c.name),
                    p,
                    p >= 0.0,
                    ">= 0",
                )?;
            }
        }
        check(
            "target_tolerance_n",
            self.target_tolerance_n,
            self.target_tolerance_n >= 0.0,
            ">= 0 N",
        )?;
        let ge = self.earth_gravity_mps2;
        check("earth_gravity_mps2", ge, ge > 0.0, "> 0 m/s²")?;
        let gt = self.target_gravity_mps2;
        check("target_gravity_mps2", gt, gt >= 0.0, ">= 0 m/s²")?;
        if gt >= ge {
            return Err(PlanError::TargetGravityNotBelowEarth {
                target: gt,
                earth: ge,
            });
        }
        let sm = self.sim_added_mass_max_kg;
        check("sim_added_mass_max_kg", sm, sm >= 0.0, ">= 0 kg")?;
        let pm = self.parasitic_mass_kg;
        check("parasitic_mass_kg", pm, pm >= 0.0, ">= 0 kg")?;
        let w = &self.weights;
        check(
            "weights.net_load_per_n2",
            w.net_load_per_n2,
            w.net_load_per_n2 >= 0.0,
            ">= 0",
        )?;
        check(
            "weights.com_offset_per_m2",
            w.com_offset_per_m2,
            w.com_offset_per_m2 >= 0.0,
            ">= 0",
        )?;
        check(
            "weights.inertial_mass_per_kg2",
            w.inertial_mass_per_kg2,
            w.inertial_mass_per_kg2 >= 0.0,
            ">= 0",
        )?;
        if let Some(t) = self.net_load_tolerance_n {
            check("net_load_tolerance_n", t, t >= 0.0, ">= 0 N")?;
        }
        if let Some(t) = self.com_offset_tolerance_m {
            check("com_offset_tolerance_m", t, t >= 0.0, ">= 0 m")?;
        }
        for (name, r) in [
            ("attachment_region", &self.attachment_region),
            ("base_footprint", &self.base_footprint),
        ] {
            check(
                &format!("{name}.x_max_m"),
                r.x_max_m,
                r.x_max_m >= r.x_min_m,
                ">= x_min_m",
            )?;
            check(
                &format!("{name}.y_max_m"),
                r.y_max_m,
                r.y_max_m >= r.y_min_m,
                ">= y_min_m",
            )?;
            check(&format!("{name}.x_min_m"), r.x_min_m, true, "finite")?;
            check(&format!("{name}.y_min_m"), r.y_min_m, true, "finite")?;
        }
        check("attachment_z_m", self.attachment_z_m, true, "finite")?;
        let (r, f) = (&self.attachment_region, &self.base_footprint);
        if !f.contains(r) {
            return Err(PlanError::AttachmentOutsideBase {
                rx0: r.x_min_m,
                rx1: r.x_max_m,
                ry0: r.y_min_m,
                ry1: r.y_max_m,
                bx0: f.x_min_m,
                bx1: f.x_max_m,
                by0: f.y_min_m,
                by1: f.y_max_m,
            });
        }
        Ok(())
    }

    /// Required offload of the original robot, `m₀(g_E − g_t)`, N.
    pub fn required_offload_n(&self) -> f64 {
        self.budget.total_mass_kg * (self.earth_gravity_mps2 - self.target_gravity_mps2)
    }
}

/// Ballast placed on one mount.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BallastAmount {
    /// Mount name.
    pub mount: String,
    /// Mass, kg.
    pub mass_kg: f64,
}

/// One ranked calibration plan.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Plan {
    /// What to do, in words, in order.
    pub actions: Vec<String>,
    /// Removable parts taken off.
    pub removed_parts: Vec<String>,
    /// Their mass, kg.
    pub removed_mass_kg: f64,
    /// Coils fitted.
    pub coils: u32,
    /// The catalogue rating fitted, or `None` for the installed rating.
    pub spring: Option<String>,
    /// Force of one fitted coil, N.
    pub force_per_coil_n: f64,
    /// Whether the coils must be bought (a catalogue entry not on hand).
    pub purchase: bool,
    /// Price of the coils to buy, when the catalogue gives one.
    pub purchase_price: Option<f64>,
    /// Offload force with these coils, N.
    pub offload_n: f64,
    /// Ballast per mount (only non-zero entries).
    pub ballast: Vec<BallastAmount>,
    /// Mass of the robot on the rig, kg (parasitic mass excluded).
    pub rig_mass_kg: f64,
    /// `m_r g_E − F`, N.
    pub net_vertical_load_n: f64,
    /// The sim robot's weight at target gravity, `m_s g_t`, N.
    pub target_vertical_load_n: f64,
    /// `net − target`, N.
    pub net_load_error_n: f64,
    /// Net load per unit gravitational mass, `L / m_r`, m/s².
    pub effective_gravity_mps2: f64,
    /// Net load per unit inertial mass, `L / (m_r + m_p)`: the vertical
    /// acceleration a free fall on the rig would show, m/s².
    pub effective_gravity_inertial_mps2: f64,
    /// Mass to add to the simulation model (negative: remove), kg.
    pub sim_added_mass_kg: f64,
    /// Where to tie the rope, base frame, m.
    pub attachment_point_m: [f64; 3],
    /// The rig robot's centre of mass, base frame, m.
    pub com_in_base_m: [f64; 3],
    /// Horizontal distance between CoM and attachment point, m.
    pub com_offset_m: f64,
    /// `m_r + m_p`, kg.
    pub rig_inertial_mass_kg: f64,
    /// `m_s0 + Δm`, kg.
    pub sim_inertial_mass_kg: f64,
    /// `rig − sim` inertial mass, kg.
    pub inertial_mass_mismatch_kg: f64,
    /// Weighted objective `w_L e_L² + w_c e_c² + w_I e_I²` (lower is better).
    pub cost: f64,
    /// Solver status of the continuous problem.
    pub status: QpStatus,
    /// Active or conflicting constraints (see [`super::qp`]).
    pub binding_constraints: Vec<String>,
    /// Outer fixed-point iterations over the moment mass `m̄`.
    pub fixed_point_iterations: u32,
}

/// The whole answer of [`plan`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationReport {
    /// Robot mass as built, kg.
    pub robot_mass_kg: f64,
    /// Rig gravity, m/s².
    pub earth_gravity_mps2: f64,
    /// Target gravity, m/s².
    pub target_gravity_mps2: f64,
    /// `m₀(g_E − g_t)`, N.
    pub required_offload_n: f64,
    /// Offload of the installed coils, N.
    pub measured_offload_n: f64,
    /// `required − measured`, N (positive: the springs are too weak).
    pub shortfall_n: f64,
    /// Which model the simulation trains on.
    pub sim_model: SimModel,
    /// Whether the best plan reaches the target load: `"target reached"`,
    /// `"target not reached"` or `"no feasible plan"`.
    pub status: ReportStatus,
    /// The best plan's net-load error, N (`None` when no plan solved).
    pub residual_n: Option<f64>,
    /// The tolerance `status` was judged with, N.
    pub target_tolerance_n: f64,
    /// Defaults and assumptions, in words.
    pub notes: Vec<String>,
    /// Plans, best first; unsolved ones last.
    pub plans: Vec<Plan>,
}

/// Whether any plan reaches the target vertical load.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ReportStatus {
    /// The best plan's |net-load error| is within the tolerance.
    TargetReached,
    /// Plans solved, but the best one misses by more than the tolerance.
    TargetNotReached,
    /// No plan's continuous problem is feasible.
    NoFeasiblePlan,
}

impl std::fmt::Display for ReportStatus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            ReportStatus::TargetReached => "target reached",
            ReportStatus::TargetNotReached => "TARGET NOT REACHED",
            ReportStatus::NoFeasiblePlan => "NO FEASIBLE PLAN",
        })
    }
}

/// Plan the calibration: enumerate discrete choices, solve each continuous QP,
/// rank. Returns an error only for invalid input; infeasible choices come back
/// as plans whose `status` says so.
pub fn plan(problem: &CalibrationProblem) -> Result<CalibrationReport, PlanError> {
    problem.validate()?;
    let parts = &problem.budget.removable_parts;
    if parts.len() > super::MAX_REMOVABLE_PARTS {
        return Err(PlanError::Item(format!(
            "{} removable parts: at most {} can be enumerated (every subset is tried)",
            parts.len(),
            super::MAX_REMOVABLE_PARTS
        )));
    }
    if problem.spring.allowed_coil_counts.len() > super::MAX_COIL_CHOICES {
        return Err(PlanError::Item(format!(
            "{} allowed coil counts: at most {} can be enumerated",
            problem.spring.allowed_coil_counts.len(),
            super::MAX_COIL_CHOICES
        )));
    }
    let coil_counts: Vec<u32> = if problem.spring.allowed_coil_counts.is_empty() {
        vec![problem.spring.installed_coils]
    } else {
        let mut c = problem.spring.allowed_coil_counts.clone();
        c.sort_unstable();
        c.dedup();
        c
    };
    let mut options: Vec<SpringOption> = coil_counts
        .iter()
        .map(|&coils| SpringOption {
            coils,
            force_per_coil_n: problem.spring.force_per_coil_n,
            catalogue: None,
        })
        .collect();
    for c in &problem.spring.catalogue {
        if c.count > super::MAX_COILS {
            return Err(PlanError::OutOfRange {
                name: format!("spring catalogue `{}` count", c.name),
                value: f64::from(c.count),
                allowed: format!("[1, {}]", super::MAX_COILS),
            });
        }
        options.extend((1..=c.count).map(|coils| SpringOption {
            coils,
            force_per_coil_n: c.force_per_coil_n,
            catalogue: Some(c),
        }));
    }
    let choices = options.len().saturating_mul(1usize << parts.len());
    if choices > super::MAX_PLAN_CHOICES {
        return Err(PlanError::Item(format!(
            "{} removable parts and {} spring options (coil counts of the installed \
             rating and of the catalogue) make {choices} plans; at most {} are solved \
             (remove parts from calibration.removable_links, coil counts or catalogue entries)",
            parts.len(),
            options.len(),
            super::MAX_PLAN_CHOICES
        )));
    }
    if problem.budget.ballast_mounts.len() > super::MAX_BALLAST_MOUNTS {
        return Err(PlanError::Item(format!(
            "{} ballast mounts: at most {} are allowed",
            problem.budget.ballast_mounts.len(),
            super::MAX_BALLAST_MOUNTS
        )));
    }
    let mut plans = Vec::new();
    for mask in 0u32..(1u32 << parts.len()) {
        let removed: Vec<usize> = (0..parts.len()).filter(|i| mask & (1 << i) != 0).collect();
        for opt in &options {
            plans.push(solve_choice(problem, &removed, opt));
        }
    }
    // Solved plans first; then by cost, with costs equal to 10⁻⁶ (several
    // plans that all reach the target exactly) ranked by the effort they ask:
    // coils to buy last, then the least mass moved (ballast, removals, the
    // simulation's added mass).
    let key = |p: &Plan| {
        let cost = if p.cost.is_finite() {
            (p.cost * 1e6).round()
        } else {
            f64::INFINITY
        };
        let moved = p.ballast.iter().map(|b| b.mass_kg).sum::<f64>()
            + p.removed_mass_kg
            + p.sim_added_mass_kg.abs();
        (!p.status.is_solved(), cost, p.purchase, moved)
    };
    plans.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0)
            .then(ka.1.total_cmp(&kb.1))
            .then(ka.2.cmp(&kb.2))
            .then(ka.3.total_cmp(&kb.3))
    });
    let measured = problem.spring.installed_offload_n();
    let required = problem.required_offload_n();
    let best = plans.first().filter(|p| p.status.is_solved());
    let residual_n = best.map(|p| p.net_load_error_n);
    let status = match residual_n {
        None => ReportStatus::NoFeasiblePlan,
        Some(r) if r.abs() <= problem.target_tolerance_n => ReportStatus::TargetReached,
        Some(_) => ReportStatus::TargetNotReached,
    };
    Ok(CalibrationReport {
        robot_mass_kg: problem.budget.total_mass_kg,
        earth_gravity_mps2: problem.earth_gravity_mps2,
        target_gravity_mps2: problem.target_gravity_mps2,
        required_offload_n: required,
        measured_offload_n: measured,
        shortfall_n: required - measured,
        sim_model: problem.sim_model,
        status,
        residual_n,
        target_tolerance_n: problem.target_tolerance_n,
        notes: problem.notes.clone(),
        plans,
    })
}

/// Solve the continuous problem for one discrete choice.
fn solve_choice(pb: &CalibrationProblem, removed: &[usize], opt: &SpringOption) -> Plan {
    let coils = opt.coils;
    let b = &pb.budget;
    let parts = &b.removable_parts;
    let mounts = &b.ballast_mounts;
    let k = mounts.len();
    let (ge, gt) = (pb.earth_gravity_mps2, pb.target_gravity_mps2);
    let force_n = f64::from(coils) * opt.force_per_coil_n;
    // Mass and first moment after removals.
    let mut m_fix = b.total_mass_kg;
    let mut s_fix = b.com_in_base_m.map(|c| c * b.total_mass_kg);
    for &i in removed {
        m_fix -= parts[i].mass_kg;
        for (s, c) in s_fix.iter_mut().zip(parts[i].com_in_base_m) {
            *s -= parts[i].mass_kg * c;
        }
    }
    let n = k + 3;
    let (i_dm, i_ax, i_ay) = (k, k + 1, k + 2);
    let as_rigged = pb.sim_model == SimModel::AsRigged;
    // Sim base mass: constant part and per-ballast coefficient.
    let (ms0_const, ms0_per_b) = if as_rigged {
        (m_fix, 1.0)
    } else {
        (b.total_mass_kg, 0.0)
    };
    // e_L = (m_fix + Σb) ge − F − (ms0_const + ms0_per_b Σb + Δ) gt
    let mut j_load = vec![ge - ms0_per_b * gt; k];
    j_load.extend([-gt, 0.0, 0.0]);
    let r0_load = m_fix * ge - force_n - ms0_const * gt;
    // e_I = (m_fix + Σb + m_p) − (ms0_const + ms0_per_b Σb + Δ)
    let mut j_inertia = vec![1.0 - ms0_per_b; k];
    j_inertia.extend([-1.0, 0.0, 0.0]);
    let r0_inertia = m_fix + pb.parasitic_mass_kg - ms0_const;
    let w = pb.weights;

    let mut m_bar = m_fix;
    let mut iterations = 0;
    let mut last: Option<(QpSolution, QpProblem)> = None;
    while iterations < 50 {
        iterations += 1;
        let mut qp = QpProblem::new(n);
        // ½·(2w)·r² = w·r², so the QP objective is the module doc's sum.
        qp.add_square(2.0 * w.net_load_per_n2, &j_load, r0_load);
        qp.add_square(2.0 * w.inertial_mass_per_kg2, &j_inertia, r0_inertia);
        let mut j_c = [vec![0.0; n], vec![0.0; n]];
        for axis in 0..2 {
            for (i, m) in mounts.iter().enumerate() {
                j_c[axis][i] = m.position_in_base_m[axis] / m_bar;
            }
            j_c[axis][i_ax + axis] = -1.0;
        }
        let r0_c = [s_fix[0] / m_bar, s_fix[1] / m_bar];
        for axis in 0..2 {
            qp.add_square(2.0 * w.com_offset_per_m2, &j_c[axis], r0_c[axis]);
        }
        for i in 0..=k {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            qp.add_square(2.0 * TIE_BREAK_PER_KG2, &e, 0.0);
        }
        for (i, m) in mounts.iter().enumerate() {
            qp.bound(i, 0.0, m.max_mass_kg, &format!("ballast on `{}`", m.name));
        }
        let dm_max = if pb.sim_compensation_allowed {
            pb.sim_added_mass_max_kg
        } else {
            0.0
        };
        if dm_max == 0.0 {
            qp.bound(i_dm, 0.0, 0.0, "sim added mass (compensation not allowed)");
        } else {
            qp.bound(i_dm, -dm_max, dm_max, "sim added mass");
        }
        let r = pb.attachment_region;
        qp.bound(i_ax, r.x_min_m, r.x_max_m, "attachment x");
        qp.bound(i_ay, r.y_min_m, r.y_max_m, "attachment y");
        if let Some(tol) = pb.net_load_tolerance_n {
            let neg: Vec<f64> = j_load.iter().map(|v| -v).collect();
            qp.at_most(
                j_load.clone(),
                tol - r0_load,
                format!("net-load error ≤ +{tol} N"),
            );
            qp.at_most(neg, tol + r0_load, format!("net-load error ≥ −{tol} N"));
        }
        if let Some(tol) = pb.com_offset_tolerance_m {
            for (axis, name) in ["x", "y"].iter().enumerate() {
                let neg: Vec<f64> = j_c[axis].iter().map(|v| -v).collect();
                qp.at_most(
                    j_c[axis].clone(),
                    tol - r0_c[axis],
                    format!("CoM offset {name} ≤ +{tol} m"),
                );
                qp.at_most(
                    neg,
                    tol + r0_c[axis],
                    format!("CoM offset {name} ≥ −{tol} m"),
                );
            }
        }
        let sol = qp.solve();
        let solved = sol.status.is_solved();
        let new_m_bar = m_fix + sol.x[..k].iter().sum::<f64>();
        let converged = !solved || k == 0 || (new_m_bar - m_bar).abs() < 1e-10;
        if solved {
            m_bar = new_m_bar;
        }
        last = Some((sol, qp));
        if converged {
            break;
        }
    }
    let Some((sol, _qp)) = last else {
        unreachable!("the loop runs at least once")
    };

    // Evaluate the plan at the solution, or, when unsolved, at the do-nothing
    // point of this discrete choice (no ballast, no sim mass, rope at the
    // CoM clamped into the region) so that the report still means something.
    let x: Vec<f64> = if sol.status.is_solved() {
        sol.x.clone()
    } else {
        let (ax, ay) = pb
            .attachment_region
            .clamp(s_fix[0] / m_fix, s_fix[1] / m_fix);
        let mut x = vec![0.0; n];
        x[i_ax] = ax;
        x[i_ay] = ay;
        x
    };
    // Clean clarabel's interior-point fuzz off the ballast: below 0.1 g
    // (no one weighs ballast finer) it is none, and the plan is evaluated so.
    let ballast: Vec<f64> = x[..k]
        .iter()
        .zip(mounts)
        .map(|(v, m)| {
            if *v < 1e-4 {
                0.0
            } else {
                v.clamp(0.0, m.max_mass_kg)
            }
        })
        .collect();
    let dm = x[i_dm];
    let attach = [x[i_ax], x[i_ay], pb.attachment_z_m];
    let m_r = m_fix + ballast.iter().sum::<f64>();
    let mut com = s_fix;
    for (bi, m) in ballast.iter().zip(mounts) {
        for (c, p) in com.iter_mut().zip(m.position_in_base_m) {
            *c += bi * p;
        }
    }
    let com = com.map(|c| c / m_r);
    let net = m_r * ge - force_n;
    let ms = if as_rigged { m_r } else { b.total_mass_kg } + dm;
    let target = ms * gt;
    let offset = ((com[0] - attach[0]).powi(2) + (com[1] - attach[1]).powi(2)).sqrt();
    let rig_inertial = m_r + pb.parasitic_mass_kg;
    let cost = w.net_load_per_n2 * (net - target).powi(2)
        + w.com_offset_per_m2 * offset.powi(2)
        + w.inertial_mass_per_kg2 * (rig_inertial - ms).powi(2);

    let mut actions = Vec::new();
    for &i in removed {
        let p = &parts[i];
        actions.push(format!(
            "remove `{}` ({:.3} kg): weight −{:.2} N",
            p.name,
            p.mass_kg,
            p.mass_kg * ge
        ));
    }
    let purchase = opt.catalogue.is_some_and(|c| !c.on_hand);
    let purchase_price = opt
        .catalogue
        .filter(|c| !c.on_hand)
        .and_then(|c| c.price_each)
        .map(|p| p * f64::from(coils));
    match opt.catalogue {
        Some(c) => {
            let price = match (purchase_price, c.price_each) {
                (Some(total), Some(each)) => format!(", {each:.2} each, {total:.2} in all"),
                _ => String::new(),
            };
            actions.push(format!(
                "{} {coils} × `{}` ({:.2} N per coil{price}) and fit them instead of the \
                 {} installed coils (offload {:.1} N instead of {:.1} N)",
                if c.on_hand { "take" } else { "buy" },
                c.name,
                c.force_per_coil_n,
                pb.spring.installed_coils,
                force_n,
                pb.spring.installed_offload_n()
            ));
        }
        None if coils != pb.spring.installed_coils => {
            actions.push(format!(
                "fit {coils} coils instead of {} (offload {:.1} N)",
                pb.spring.installed_coils, force_n
            ));
        }
        None => {}
    }
    let mut ballast_out = Vec::new();
    for (bi, m) in ballast.iter().zip(mounts) {
        if *bi > 0.0 {
            actions.push(format!("add {bi:.3} kg ballast at mount `{}`", m.name));
            ballast_out.push(BallastAmount {
                mount: m.name.clone(),
                mass_kg: *bi,
            });
        }
    }
    if sol.status.is_solved() {
        actions.push(format!(
            "tie the rope at ({:.4}, {:.4}, {:.4}) m in the base frame (CoM at ({:.4}, {:.4}))",
            attach[0], attach[1], attach[2], com[0], com[1]
        ));
        if dm.abs() > 1e-6 {
            actions.push(format!(
                "{} {:.3} kg {} the target-gravity simulation model",
                if dm > 0.0 { "add" } else { "remove" },
                dm.abs(),
                if dm > 0.0 { "to" } else { "from" }
            ));
        }
    } else {
        actions.push(format!(
            "no feasible plan with these choices ({}); values shown are for doing nothing else",
            sol.status
        ));
    }
    Plan {
        actions,
        removed_parts: removed.iter().map(|&i| parts[i].name.clone()).collect(),
        removed_mass_kg: removed.iter().map(|&i| parts[i].mass_kg).sum(),
        coils,
        spring: opt.catalogue.map(|c| c.name.clone()),
        force_per_coil_n: opt.force_per_coil_n,
        purchase,
        purchase_price,
        offload_n: force_n,
        ballast: ballast_out,
        rig_mass_kg: m_r,
        net_vertical_load_n: net,
        target_vertical_load_n: target,
        net_load_error_n: net - target,
        effective_gravity_mps2: net / m_r,
        effective_gravity_inertial_mps2: net / rig_inertial,
        sim_added_mass_kg: dm,
        attachment_point_m: attach,
        com_in_base_m: com,
        com_offset_m: offset,
        rig_inertial_mass_kg: rig_inertial,
        sim_inertial_mass_kg: ms,
        inertial_mass_mismatch_kg: rig_inertial - ms,
        cost,
        status: sol.status,
        binding_constraints: sol.binding,
        fixed_point_iterations: iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper() -> CalibrationProblem {
        CalibrationProblem {
            budget: MassBudget {
                total_mass_kg: 15.65,
                com_in_base_m: [0.0, 0.0, 0.0],
                removable_parts: vec![RemovablePart {
                    name: "battery".into(),
                    mass_kg: 0.8,
                    com_in_base_m: [-0.05, 0.0, 0.03],
                }],
                ballast_mounts: vec![],
            },
            spring: SpringSupply {
                force_per_coil_n: 58.6,
                installed_coils: 2,
                allowed_coil_counts: vec![],
                catalogue: vec![],
            },
            earth_gravity_mps2: 9.81,
            target_gravity_mps2: 1.62,
            sim_compensation_allowed: true,
            sim_added_mass_max_kg: 3.0,
            sim_model: SimModel::Original,
            parasitic_mass_kg: 1.5,
            attachment_region: BaseRect {
                x_min_m: -0.1,
                x_max_m: 0.1,
                y_min_m: -0.05,
                y_max_m: 0.05,
            },
            attachment_z_m: 0.05,
            base_footprint: BaseRect {
                x_min_m: -0.2,
                x_max_m: 0.2,
                y_min_m: -0.15,
                y_max_m: 0.15,
            },
            weights: PlanWeights {
                inertial_mass_per_kg2: 0.0,
                ..PlanWeights::default()
            },
            net_load_tolerance_n: None,
            com_offset_tolerance_m: None,
            target_tolerance_n: 0.5,
            notes: vec![],
        }
    }

    #[test]
    fn battery_removal_shifts_com_and_rope_follows() {
        let r = plan(&paper()).unwrap();
        let best = &r.plans[0];
        assert_eq!(best.removed_parts, vec!["battery".to_string()]);
        // New CoM x = (0 − 0.8·(−0.05)) / 14.85.
        let cx = 0.8 * 0.05 / 14.85;
        assert!((best.com_in_base_m[0] - cx).abs() < 1e-9);
        assert!(
            (best.attachment_point_m[0] - cx).abs() < 1e-6,
            "{:?}",
            best.attachment_point_m
        );
        assert!(best.com_offset_m < 1e-6);
    }

    /// With no inertial weight and no ballast the QP reduces to
    /// min (r0 − g_t Δ)² → Δ = r0 / g_t exactly (up to the ε tie-breaker).
    #[test]
    fn sim_mass_is_load_residual_over_target_gravity() {
        let r = plan(&paper()).unwrap();
        let best = &r.plans[0];
        let r0 = 14.85 * 9.81 - 117.2 - 15.65 * 1.62;
        assert!(
            (best.sim_added_mass_kg - r0 / 1.62).abs() < 1e-5,
            "{}",
            best.sim_added_mass_kg
        );
        assert!(best.net_load_error_n.abs() < 1e-4);
    }

    /// Hand-solved with an inertial weight: min (r0 − g_t Δ)² + w (d0 − Δ)²
    /// gives Δ = (g_t r0 + w d0) / (g_t² + w).
    #[test]
    fn inertial_weight_trades_against_load_as_hand_solved() {
        let mut p = paper();
        p.weights.inertial_mass_per_kg2 = 0.5;
        let r = plan(&p).unwrap();
        let best = r
            .plans
            .iter()
            .find(|pl| pl.removed_parts.len() == 1)
            .unwrap();
        let r0 = 14.85 * 9.81 - 117.2 - 15.65 * 1.62;
        let d0 = 14.85 + 1.5 - 15.65;
        let dm = (1.62 * r0 + 0.5 * d0) / (1.62 * 1.62 + 0.5);
        assert!(
            (best.sim_added_mass_kg - dm).abs() < 1e-5,
            "{} vs {dm}",
            best.sim_added_mass_kg
        );
    }

    /// Ballast pulls the CoM into a region that excludes it; hand solution:
    /// one mount at x = 0.2 m, CoM at x = −0.05 m with 10 kg, rope fixed at
    /// x = 0. Offset-only objective: 0 = (−0.5 + 0.2 b)/(10 + b) → b = 2.5 kg.
    #[test]
    fn ballast_moves_com_into_region_via_fixed_point() {
        let mut p = paper();
        p.budget = MassBudget {
            total_mass_kg: 10.0,
            com_in_base_m: [-0.05, 0.0, 0.0],
            removable_parts: vec![],
            ballast_mounts: vec![BallastMount {
                name: "front".into(),
                position_in_base_m: [0.2, 0.0, 0.0],
                max_mass_kg: 5.0,
            }],
        };
        p.attachment_region = BaseRect {
            x_min_m: 0.0,
            x_max_m: 0.0,
            y_min_m: -0.05,
            y_max_m: 0.05,
        };
        p.weights = PlanWeights {
            net_load_per_n2: 0.0,
            com_offset_per_m2: 1e4,
            inertial_mass_per_kg2: 0.0,
        };
        let r = plan(&p).unwrap();
        let best = &r.plans[0];
        assert!(best.status.is_solved());
        assert!(
            (best.ballast[0].mass_kg - 2.5).abs() < 1e-3,
            "{:?}",
            best.ballast
        );
        assert!(best.com_offset_m < 1e-4, "{}", best.com_offset_m);
        assert!(best.fixed_point_iterations > 1);
    }

    #[test]
    fn coil_counts_are_enumerated() {
        let mut p = paper();
        p.spring.allowed_coil_counts = vec![1, 2, 3];
        let r = plan(&p).unwrap();
        assert_eq!(r.plans.len(), 6);
        // Measured offload stays that of the installed coils.
        assert!((r.measured_offload_n - 117.2).abs() < 1e-9);
    }

    #[test]
    fn nonsense_values_are_rejected() {
        let mut p = paper();
        p.target_gravity_mps2 = 9.81;
        assert!(matches!(
            plan(&p),
            Err(PlanError::TargetGravityNotBelowEarth { .. })
        ));
        let mut p = paper();
        p.budget.removable_parts[0].mass_kg = -0.8;
        let e = plan(&p).unwrap_err().to_string();
        assert!(e.contains("battery") && e.contains("-0.8"), "{e}");
        let mut p = paper();
        p.attachment_region.x_max_m = 0.5;
        assert!(matches!(
            plan(&p),
            Err(PlanError::AttachmentOutsideBase { .. })
        ));
        let mut p = paper();
        p.budget.total_mass_kg = f64::NAN;
        assert!(plan(&p).is_err());
    }
}
