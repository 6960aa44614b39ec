//! `[sim]`: the physics step, the length of the run and its random seed.

use serde::{Deserialize, Serialize};

use super::validate::Checker;

/// Smallest physics step accepted, s.
pub const MIN_DT_S: f64 = 1e-4;
/// Largest physics step accepted, s: beyond it contact and the PD loop lose
/// stability for a robot of Magnecko's size.
pub const MAX_DT_S: f64 = 0.01;
/// Largest physics step accepted in mode `rig`, s. The rig solves the rope,
/// the coils and the guide friction together with the robot's effective mass
/// at the tie point, but takes the robot's own acceleration (everything but
/// the rope) from the step before; the friction's steep slope (μφT/v_s ≈ 4 kN·s/m)
/// locks the rope end, so that lag feeds back through the robot's joints, and
/// at 10 ms it rings in a period-2 cycle (measured ±10.8 N on the hanging
/// Magnecko; still at 8 ms; docs/simulation.md).
pub const MAX_RIG_DT_S: f64 = 0.008;
/// Most solver substeps or stabilisation passes accepted per step.
pub const MAX_SOLVER_PASSES: usize = 16;
/// Longest run accepted, s.
pub const MAX_DURATION_S: f64 = 600.0;

/// How the robot's joints are simulated in rapier.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Articulation {
    /// A reduced-coordinate multibody: joints hold exactly. About 4x slower
    /// than impulse joints (docs/robot-models.md).
    Multibody,
    /// Rigid bodies tied by rapier's impulse joints: joints are constraints
    /// solved with the contacts, and may drift slightly. It passes the same
    /// standing-torque fidelity tests as the multibody (within 1 %) at about 4x
    /// its speed (docs/robot-models.md).
    Impulse,
    /// offload-twin's own reduced-coordinate engine (`robot::reduced`), the
    /// default: joints exact, one sparse mass-matrix factorisation per step,
    /// floor contacts and joint limits by projected Gauss–Seidel; about 4x the
    /// speed of `impulse` (docs/simulation.md). Not rapier; `solver_substeps` and
    /// `stabilization_iterations` do not apply to it.
    #[default]
    Reduced,
}

/// `[sim]`: stepping of the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SimParams {
    /// Physics step, s. Default 0.002; allowed range [0.0001, 0.01].
    pub dt_s: f64,
    /// Length of the run, s. Default 15 (paper, Results: 15 s experiments);
    /// allowed range (0, 600].
    pub duration_s: f64,
    /// Seed of every random draw in the run (noise, initial perturbations).
    /// Default 0. The same scenario and seed give the same run.
    pub seed: u64,
    /// Joint model. Default `reduced`.
    pub articulation: Articulation,
    /// rapier substeps per physics step (its `num_solver_iterations`: each is one
    /// TGS-soft substep of `dt_s / n`). Default 4 (rapier's default); 1..=16.
    pub solver_substeps: usize,
    /// Extra unbiased (stabilisation) passes per substep, in which rapier solves
    /// contact friction. Default 2; 0..=16 (docs/robot-models.md: 1 lets a
    /// multibody's stance creep).
    pub stabilization_iterations: usize,
}

impl Default for SimParams {
    fn default() -> Self {
        SimParams {
            dt_s: 0.002,
            duration_s: 15.0,
            seed: 0,
            articulation: Articulation::Reduced,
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
        c.closed("sim.dt_s", self.dt_s, MIN_DT_S, MAX_DT_S, "s");
        if rig && self.dt_s > MAX_RIG_DT_S && self.dt_s <= MAX_DT_S {
            c.push(
                "sim.dt_s",
                format!(
                    "value {} is out of range in mode `rig`; allowed range [{MIN_DT_S}, {MAX_RIG_DT_S}] s \
                     (above {} ms the rope's guide friction, solved with the robot's effective mass but \
                     the robot's own acceleration one step old, rings in a period-2 cycle: docs/simulation.md)",
                    self.dt_s,
                    MAX_RIG_DT_S * 1e3
                ),
            );
        }
        c.open_closed("sim.duration_s", self.duration_s, 0.0, MAX_DURATION_S, "s");
        let max = MAX_SOLVER_PASSES as u64;
        c.closed_int(
            "sim.solver_substeps",
            self.solver_substeps as u64,
            1,
            max,
            "",
        );
        c.closed_int(
            "sim.stabilization_iterations",
            self.stabilization_iterations as u64,
            0,
            max,
            "",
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
}
