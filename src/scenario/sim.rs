//! `[sim]`: the physics step, the length of the run, its random seed and
//! what the seed varies (`[sim.perturbation]`, `[sim.observation_noise]`;
//! the rig's operator push noise is `rig.gantry.operator.push_noise_*`).

use serde::{Deserialize, Serialize};

use super::validate::Checker;

/// The joint model: the robot crate's engine enum, used as it is. Serde names
/// `reduced` (default), `impulse` (`impulse_joints` accepted, deprecated) and
/// `multibody`.
pub use robot::ArticulationKind;
use robot::randomize::{InitialPerturbation, ObservationNoise};
use robot::{ParamRange, WorldParams};

/// Physics steps accepted in mode `rig`: [0.0001, 0.008] s, the robot crate's
/// `WorldParams::DT_S` with a lower top. The rig solves the rope, the coils and
/// the guide friction together with the robot's effective mass at the tie
/// point, but takes the robot's own acceleration (everything but the rope) from
/// the step before; the friction's steep slope (μφT/v_s ≈ 4 kN·s/m) locks the
/// rope end, so that lag feeds back through the robot's joints, and at 10 ms it
/// rings in a period-2 cycle (measured ±10.8 N on the hanging Magnecko; still
/// at 8 ms; docs/simulation.md).
pub const RIG_DT_S: ParamRange = ParamRange::closed(WorldParams::DT_S.min, 0.008, "s");

/// Longest run accepted, s.
pub const MAX_DURATION_S: f64 = 600.0;

/// `[sim]`: stepping of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Physics step, s. Default 0.002; allowed range `robot::WorldParams::DT_S`,
    /// [0.0001, 0.01] s.
    pub dt_s: f64,
    /// Length of the run, s. Default 15 (paper, Results: 15 s experiments);
    /// allowed range (0, 600].
    pub duration_s: f64,
    /// Seed of every random draw in the run: the initial-state perturbation
    /// (`perturbation`), the observation noise (`observation_noise`) and, on
    /// the rig, the operator's push noise. Default 0. The same scenario and
    /// seed give the same run.
    pub seed: u64,
    /// `[sim.perturbation]`: half-widths of the uniform initial-state
    /// perturbation the seed draws (joint offsets, base yaw, base x-y
    /// position; `robot::randomize::InitialPerturbation`). Default all 0:
    /// every seed starts from the same state.
    pub perturbation: InitialPerturbation,
    /// `[sim.observation_noise]`: Isaac Lab-style uniform noise on what the
    /// controller reads, one half-width per term
    /// (`robot::randomize::ObservationNoise`). Default all 0: no noise.
    pub observation_noise: ObservationNoise,
    /// Joint model. Default `reduced`.
    pub articulation: ArticulationKind,
    /// rapier substeps per physics step (its `num_solver_iterations`: each is one
    /// TGS-soft substep of `dt_s / n`). Default 4 (rapier's default); allowed
    /// range `robot::WorldParams::SOLVER_ITERATIONS`, [1, 16].
    pub solver_substeps: usize,
    /// Extra unbiased (stabilisation) passes per substep, in which rapier solves
    /// contact friction. Default 2; allowed range
    /// `robot::WorldParams::STABILIZATION_ITERATIONS`, [0, 16]
    /// (docs/robot-models.md: 1 lets a multibody's stance creep).
    pub stabilization_iterations: usize,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt_s: 0.002,
            duration_s: 15.0,
            seed: 0,
            perturbation: InitialPerturbation::default(),
            observation_noise: ObservationNoise::default(),
            articulation: ArticulationKind::Reduced,
            solver_substeps: 4,
            stabilization_iterations: 2,
        }
    }
}

impl SimParams {
    /// Number of physics steps in the run, rounded up.
    pub fn step_count(&self) -> u64 {
        (self.duration_s / self.dt_s - 1e-9).ceil().max(0.0) as u64
    }

    pub(crate) fn check(&self, c: &mut Checker, rig: bool) {
        c.range("sim.dt_s", self.dt_s, &WorldParams::DT_S);
        if rig && WorldParams::DT_S.contains(self.dt_s) && !RIG_DT_S.contains(self.dt_s) {
            c.push(
                "sim.dt_s",
                format!(
                    "value {} is out of range in mode `rig`; allowed range {RIG_DT_S} \
                     (above {} ms the rope's guide friction, solved with the robot's effective mass but \
                     the robot's own acceleration one step old, rings in a period-2 cycle: docs/simulation.md)",
                    self.dt_s,
                    RIG_DT_S.max * 1e3
                ),
            );
        }
        c.open_closed("sim.duration_s", self.duration_s, 0.0, MAX_DURATION_S, "s");
        for (name, value, range) in self.perturbation.ranges() {
            c.range(&format!("sim.perturbation.{name}"), value, &range);
        }
        for (name, value, range) in self.observation_noise.ranges() {
            c.range(&format!("sim.observation_noise.{name}"), value, &range);
        }
        c.range(
            "sim.solver_substeps",
            self.solver_substeps as f64,
            &WorldParams::SOLVER_ITERATIONS,
        );
        c.range(
            "sim.stabilization_iterations",
            self.stabilization_iterations as f64,
            &WorldParams::STABILIZATION_ITERATIONS,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_run_is_7500_steps() {
        assert_eq!(SimParams::default().step_count(), 7500);
    }

    #[test]
    fn rig_mode_rejects_steps_above_8_ms_and_says_why() {
        let mut c = Checker::default();
        SimParams {
            dt_s: 0.01,
            ..Default::default()
        }
        .check(&mut c, true);
        assert_eq!(c.violations.len(), 1);
        assert!(
            c.violations[0].message.contains("0.008"),
            "{:?}",
            c.violations
        );
        assert!(c.violations[0].message.contains("period-2"));
        let mut c = Checker::default();
        SimParams {
            dt_s: 0.008,
            ..Default::default()
        }
        .check(&mut c, true);
        assert!(c.violations.is_empty());
    }

    #[test]
    fn step_outside_range_is_rejected() {
        for dt_s in [0.0, 5e-5, 0.02, f64::NAN] {
            let mut c = Checker::default();
            SimParams {
                dt_s,
                ..Default::default()
            }
            .check(&mut c, false);
            assert_eq!(c.violations.len(), 1, "dt_s = {dt_s}");
            assert_eq!(c.violations[0].field, "sim.dt_s");
        }
    }

    #[test]
    fn ranges_are_the_robot_crates_and_read_in_interval_notation() {
        let mut c = Checker::default();
        SimParams {
            solver_substeps: 17,
            stabilization_iterations: 17,
            ..Default::default()
        }
        .check(&mut c, false);
        let messages: Vec<&str> = c.violations.iter().map(|v| v.message.as_str()).collect();
        assert_eq!(
            messages,
            [
                "value 17 is out of range; allowed range [1, 16]",
                "value 17 is out of range; allowed range [0, 16]"
            ]
        );
        let mut c = Checker::default();
        SimParams {
            dt_s: 0.5,
            ..Default::default()
        }
        .check(&mut c, false);
        assert_eq!(
            c.violations[0].message,
            "value 0.5 is out of range; allowed range [0.0001, 0.01] s"
        );
        // what the scenario accepts, the robot crate accepts
        for dt_s in [WorldParams::DT_S.min, WorldParams::DT_S.max] {
            let params = WorldParams {
                dt_s,
                ..WorldParams::default()
            };
            assert!(params.validate().is_ok(), "dt_s = {dt_s}");
        }
    }

    #[test]
    fn what_the_seed_varies_is_checked_against_its_ranges() {
        let mut c = Checker::default();
        let mut sim = SimParams::default();
        sim.perturbation.base_yaw_rad = 4.0;
        sim.observation_noise.joint_vel_radps = -1.0;
        sim.check(&mut c, false);
        let fields: Vec<&str> = c.violations.iter().map(|v| v.field.as_str()).collect();
        assert_eq!(
            fields,
            [
                "sim.perturbation.base_yaw_rad",
                "sim.observation_noise.joint_vel_radps"
            ]
        );
        assert!(
            c.violations[0].message.contains("[0, 3.14"),
            "{:?}",
            c.violations
        );
    }

    #[test]
    fn the_deprecated_articulation_spelling_is_still_read() {
        #[derive(serde::Deserialize)]
        struct T {
            a: ArticulationKind,
        }
        let t: T = toml::from_str("a = \"impulse_joints\"").unwrap();
        assert_eq!(t.a, ArticulationKind::ImpulseJoints);
        let t: T = toml::from_str("a = \"impulse\"").unwrap();
        assert_eq!(t.a, ArticulationKind::ImpulseJoints);
        assert_eq!(ArticulationKind::ImpulseJoints.name(), "impulse");
    }
}
