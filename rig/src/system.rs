//! The whole rig as one engine-independent force element.
//!
//! [`Rig`] couples the tensioner (spring pack or counterweight), the rope, the
//! guide and the gantry. The coupled simulation calls [`Rig::step_with`] once
//! per physics step, at the start of the step, with the attachment point's
//! position, velocity and inverse effective mass ([`Attachment`]), and applies
//! [`RigOutput::force_on_robot_world_n`] to the robot for that step.
//!
//! Model (see `docs/rig-models.md`): the tensioner has one coordinate `x`
//! (spring extension or counterweight payout) with effective mass `m`:
//! `m ẍ = T(x, ẋ) − F_pull(x, ẋ)`, with the rope's spring-side tension
//! `T = max(0, EA (ℓ − L0)/L0 + c ℓ')`, `ℓ = D − x + ρ`, ρ the robot-side
//! length `|p_attach − p_exit|`. Across the guide
//! `T_robot = T e^(μ φ tanh(ẋ / v_s))`; the robot feels `T_robot` along the
//! rope, the gantry the opposite force.
//!
//! Coupling (docs/simulation.md): the step advances the rig over `[t, t + dt]`
//! together with the robot as the rope sees it, a point of inverse mass
//! `w = ûᵀ W û` along the rope direction `û` at `t` moving under its own
//! acceleration (the last step's, less the rope's share) and the rope tension.
//! Rope, coils, guide friction and robot are thus one implicit system, and the
//! robot gets the step's mean robot-side tension along `û(t)`: the gradient of
//! the rope's potential where the robot's (symplectic) step evaluates its
//! forces. The attachment is re-read from the robot every step.
//!
//! Integration: backward Euler on the tensioner `(x, ẋ)` and the rope length's
//! rate with a safeguarded Newton solve per sub-step (the robot end is
//! eliminated in closed form); sub-step `h = clamp(T_min / 50, 0.1 ms, 1 ms)`
//! with `T_min` the shortest period `2π √(m / (EA/L0 + k_stop))`. Backward
//! Euler is unconditionally stable for this stiff system; the sub-step bounds
//! its numerical damping (≈ ω h / 2 per radian) at physical masses. The gantry
//! is advanced explicitly in the same sub-steps with the previous sub-step's
//! rope force (its coupling is soft: `T/h` ≈ 60 N/m against 40 kg).

use crate::counterweight::counterweight_pull_n;
use crate::error::{RigError, check_input_finite};
use crate::gantry::{FollowMode, GantryParams, GantryState, TravelLimit, step_gantry};
use crate::guide::{robot_side_tension_n, total_wrap_rad};
use crate::load_cell::{LoadCell, LoadCellPosition};
use crate::off_vertical::{rope_angle_from_vertical_rad, rope_force_on_attachment_n};
use crate::params::{OffloadKind, RigParams};
use crate::spring::{EndStopSide, SpringLaw, SpringState, end_stop_force_n};
use crate::tension_control::{Measurement, TensionController};
use crate::winch::{WinchParams, available_force_n, current_loop_step_n, electrical_power_w};
use nalgebra::{Matrix3, Vector2, Vector3};
use serde::{Deserialize, Serialize};
use std::fmt;

/// Numerical floor of the tensioner's mass when `switches.parasitic_mass` is
/// off, kg: small enough to be quasi-static (inertial force < 0.1 N at
/// 100 m/s²), large enough to keep the sub-step equation well posed when the
/// rope is slack.
pub const MASS_FLOOR_KG: f64 = 1.0e-3;

/// Something that happened during a step, reported at its onset.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum RigEvent {
    /// The tensioner reached an end stop of its stroke.
    EndStop {
        /// Which end.
        side: EndStopSide,
        /// Extension (spring) or payout (counterweight) when it happened, m.
        extension_m: f64,
    },
    /// The rope went slack.
    Slack {
        /// Extension (spring) or payout (counterweight) when it happened, m.
        extension_m: f64,
    },
    /// The active offload's motor reached its torque or speed limit: the
    /// pull it could give fell short of the controller's command.
    MotorSaturation {
        /// The pull the current loop asked for, N.
        command_n: f64,
        /// The pull the motor gave, N.
        limit_n: f64,
        /// Payout rate of the drum when it happened, m/s.
        payout_rate_mps: f64,
    },
    /// The gantry reached a travel limit.
    TravelLimit {
        /// Which limit.
        limit: TravelLimit,
        /// Gantry position when it happened, m.
        position_m: [f64; 2],
    },
}

impl fmt::Display for RigEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RigEvent::EndStop { side, extension_m } => {
                write!(
                    f,
                    "tensioner reached its {side:?} end stop at {extension_m:.4} m"
                )
            }
            RigEvent::Slack { extension_m } => {
                write!(
                    f,
                    "rope went slack at tensioner extension {extension_m:.4} m"
                )
            }
            RigEvent::MotorSaturation {
                command_n,
                limit_n,
                payout_rate_mps,
            } => write!(
                f,
                "winch motor saturated: {command_n:.1} N asked, {limit_n:.1} N given at payout rate {payout_rate_mps:.3} m/s"
            ),
            RigEvent::TravelLimit { limit, position_m } => write!(
                f,
                "gantry reached travel limit {limit:?} at ({:.3}, {:.3}) m",
                position_m[0], position_m[1]
            ),
        }
    }
}

/// The robot at the rope's attachment point at the start of a step, as the
/// rig needs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attachment {
    /// Position of the attachment point, m, world frame.
    pub position_world_m: Vector3<f64>,
    /// Its velocity, m/s, world frame.
    pub velocity_world_mps: Vector3<f64>,
    /// Its inverse effective mass, 1/kg (3×3, world axes): the point's
    /// velocity change per unit impulse applied at it, `J H⁻¹ Jᵀ` of the robot
    /// (symmetric, positive semi-definite). Zero: the attachment moves as
    /// prescribed, whatever the rope does.
    pub inverse_mass_per_kg: Matrix3<f64>,
}

impl Attachment {
    /// An attachment whose motion is prescribed (infinitely heavy): the rig
    /// extrapolates it over the step with the given velocity and the last
    /// step's acceleration.
    pub fn prescribed(position_world_m: Vector3<f64>, velocity_world_mps: Vector3<f64>) -> Self {
        Attachment {
            position_world_m,
            velocity_world_mps,
            inverse_mass_per_kg: Matrix3::zeros(),
        }
    }
}

/// What the rig does in one step from t to t + dt: the forces are the step's
/// means (what the robot and the gantry receive over the step); the geometry
/// and the tensioner's state are those at t, where the force's direction is
/// taken; the flags are those at t + dt.
#[derive(Debug, Clone, PartialEq)]
pub struct RigOutput {
    /// Force of the rope on the robot's attachment point, N, world frame.
    pub force_on_robot_world_n: Vector3<f64>,
    /// Force of the rope system on the gantry, N, world frame
    /// (= −`force_on_robot_world_n`, Newton's third law).
    pub force_on_gantry_world_n: Vector3<f64>,
    /// Rope tension at the robot, N.
    pub tension_robot_side_n: f64,
    /// Rope tension at the tensioner, N.
    pub tension_spring_side_n: f64,
    /// Spring extension (counterweight: payout from the start), m.
    pub spring_extension_m: f64,
    /// Rate of `spring_extension_m`, m/s (positive: rope paying out).
    pub spring_velocity_mps: f64,
    /// Angle of the rope from the vertical, rad.
    pub rope_angle_rad: f64,
    /// Horizontal distance between the attachment and the guide exit, m.
    pub radial_offset_m: f64,
    /// Horizontal magnitude of the force on the robot, N (paper's F_ε,r).
    pub radial_error_n: f64,
    /// Robot-side tension minus the force's vertical component, N (F_ε,z).
    pub vertical_error_n: f64,
    /// Position of the guide exit, m, world frame.
    pub guide_exit_world_m: Vector3<f64>,
    /// Gantry position in the world x-y plane, m.
    pub gantry_position_m: Vector2<f64>,
    /// Gantry velocity in the world x-y plane, m/s.
    pub gantry_velocity_mps: Vector2<f64>,
    /// The rope is slack at the end of the step.
    pub rope_slack: bool,
    /// The tensioner is against an end stop at the end of the step.
    pub at_end_stop: Option<EndStopSide>,
    /// The active offload's winch (`offload = "active"` only).
    pub winch: Option<WinchOutput>,
    /// Events whose onset happened during this step.
    pub events: Vec<RigEvent>,
}

/// The active offload's winch after a step: the motor's pull and the
/// controller's view at t + dt, and the run's totals so far.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WinchOutput {
    /// The tension controller's set point, N.
    pub set_point_n: f64,
    /// The motor's pull on the rope, N.
    pub motor_force_n: f64,
    /// The command the motor's current loop follows, N.
    pub command_n: f64,
    /// The last (filtered) load-cell reading, N.
    pub measured_tension_n: f64,
    /// The motor is at its torque or speed limit.
    pub saturated: bool,
    /// Mean electrical power drawn over the step (regeneration counted as
    /// 0: no energy is fed back), W.
    pub electrical_power_w: f64,
    /// Electrical energy drawn since the start, J.
    pub energy_drawn_j: f64,
    /// Time spent saturated since the start, s.
    pub saturated_s: f64,
    /// Saturation onsets since the start.
    pub saturations: u64,
}

/// The tensioner's force law, resolved from the parameters and switches.
#[derive(Debug, Clone, PartialEq)]
enum Tensioner {
    Springs(SpringLaw),
    Counterweight {
        weight_n: f64,
        friction_n: f64,
        smoothing_mps: f64,
        rise_max_m: f64,
        fall_max_m: f64,
        stop_stiffness_n_per_m: f64,
        stop_damping_ns_per_m: f64,
    },
    /// The winch: the motor's pull, held over a sub-step (the current loop
    /// and the controller advance between sub-steps, `ActiveWinch`).
    Active {
        force_n: f64,
    },
    Ideal {
        force_n: f64,
    },
}

impl Tensioner {
    /// Pull on the rope (without inertia), its slopes `(dF/dx, dF/dv)` and
    /// the engaged end stop.
    fn pull(&self, x_m: f64, v_mps: f64) -> (f64, f64, f64, Option<EndStopSide>) {
        match self {
            Tensioner::Springs(law) => law.pull(x_m, v_mps),
            Tensioner::Counterweight {
                weight_n,
                friction_n,
                smoothing_mps,
                rise_max_m,
                fall_max_m,
                stop_stiffness_n_per_m,
                stop_damping_ns_per_m,
            } => {
                let f = counterweight_pull_n(*weight_n, *friction_n, *smoothing_mps, v_mps);
                let c = (v_mps / smoothing_mps).cosh();
                let df_dv = friction_n / (smoothing_mps * c * c);
                // Shift so that the stops sit at −fall_max and +rise_max.
                let (f_stop, side) = end_stop_force_n(
                    rise_max_m + fall_max_m,
                    *stop_stiffness_n_per_m,
                    *stop_damping_ns_per_m,
                    x_m + fall_max_m,
                    v_mps,
                );
                let (ds_dx, ds_dv) = if f_stop != 0.0 {
                    (*stop_stiffness_n_per_m, *stop_damping_ns_per_m)
                } else {
                    (0.0, 0.0)
                };
                (f + f_stop, ds_dx, df_dv + ds_dv, side)
            }
            Tensioner::Active { force_n } | Tensioner::Ideal { force_n } => {
                (*force_n, 0.0, 0.0, None)
            }
        }
    }

    fn stop_stiffness_n_per_m(&self) -> f64 {
        match self {
            Tensioner::Springs(law) => law.end_stop_stiffness_n_per_m,
            Tensioner::Counterweight {
                stop_stiffness_n_per_m,
                ..
            } => *stop_stiffness_n_per_m,
            Tensioner::Active { .. } | Tensioner::Ideal { .. } => 0.0,
        }
    }
}

/// The active offload's winch, load cell and controller with their state,
/// as the rig steps them between its sub-steps.
#[derive(Debug, Clone)]
struct ActiveWinch {
    params: WinchParams,
    controller: TensionController,
    load_cell: LoadCell,
    feedforward: bool,
    position: LoadCellPosition,
    current_lag: bool,
    saturation: bool,
    /// The motor's pull now, N.
    force_n: f64,
    saturated: bool,
    /// Tension at the load cell at the end of the last sub-step, N.
    tension_n: f64,
    /// Last load-cell reading, N.
    measured_n: f64,
    /// The rope end's rate at the last sample, m/s.
    last_rope_rate_mps: Option<f64>,
    energy_drawn_j: f64,
    saturated_s: f64,
    saturations: u64,
}

impl ActiveWinch {
    /// Before a sub-step of `h_s`: sample the loop if due, advance the
    /// command and the current loop, apply the motor's limits at the drum's
    /// payout rate `payout_mps`; returns the pull held over the sub-step.
    fn before_substep(
        &mut self,
        h_s: f64,
        payout_mps: f64,
        rope_rate_mps: f64,
        events: &mut Vec<RigEvent>,
    ) -> f64 {
        if self.controller.sample_due(h_s) {
            let period_s = 1.0 / self.controller_rate_hz();
            self.measured_n = self.load_cell.sample(self.tension_n, period_s);
            let (rate, accel) = if self.feedforward {
                let accel = self
                    .last_rope_rate_mps
                    .map_or(0.0, |last| (rope_rate_mps - last) / period_s);
                (rope_rate_mps, accel)
            } else {
                (0.0, 0.0)
            };
            self.last_rope_rate_mps = Some(rope_rate_mps);
            self.controller.sample(
                &Measurement {
                    tension_n: self.measured_n,
                    payout_rate_mps: payout_mps,
                    rope_end_rate_mps: rate,
                    rope_end_accel_mps2: accel,
                },
                self.saturated,
            );
        }
        let command_n = self.controller.advance(h_s);
        let lagged_n = if self.current_lag {
            current_loop_step_n(
                self.force_n,
                command_n,
                self.params.current_loop_bandwidth_hz,
                h_s,
            )
        } else {
            command_n
        };
        let (force_n, saturated) = if self.saturation {
            available_force_n(
                lagged_n,
                payout_mps,
                self.params.peak_force_n(),
                self.params.no_load_rope_speed_mps(),
            )
        } else {
            (lagged_n, false)
        };
        if saturated {
            if !self.saturated {
                self.saturations += 1;
                events.push(RigEvent::MotorSaturation {
                    command_n: lagged_n,
                    limit_n: force_n,
                    payout_rate_mps: payout_mps,
                });
            }
            self.saturated_s += h_s;
        }
        self.saturated = saturated;
        self.force_n = force_n;
        force_n
    }

    /// After a sub-step: the tension the load cell will read and the energy
    /// drawn at the payout rate `payout_mps`; returns the electrical power
    /// drawn, W (0 while regenerating).
    fn after_substep(&mut self, h_s: f64, (winch_n, robot_n): (f64, f64), payout_mps: f64) -> f64 {
        self.tension_n = match self.position {
            LoadCellPosition::Winch => winch_n,
            LoadCellPosition::Attachment => robot_n,
        };
        let power_w = electrical_power_w(self.force_n, payout_mps, &self.params).max(0.0);
        self.energy_drawn_j += power_w * h_s;
        power_w
    }

    fn controller_rate_hz(&self) -> f64 {
        self.controller.loop_rate_hz()
    }

    fn output(&self, electrical_power_w: f64) -> WinchOutput {
        WinchOutput {
            set_point_n: self.controller.set_point_n(),
            motor_force_n: self.force_n,
            command_n: self.controller.command_n(),
            measured_tension_n: self.measured_n,
            saturated: self.saturated,
            electrical_power_w,
            energy_drawn_j: self.energy_drawn_j,
            saturated_s: self.saturated_s,
            saturations: self.saturations,
        }
    }
}

/// What the rig remembers of the last step to estimate the robot's own
/// acceleration at the attachment (everything but the rope).
#[derive(Debug, Clone, Copy, PartialEq)]
struct LastStep {
    /// Attachment velocity at the start of the last step, m/s, world frame.
    velocity_world_mps: Vector3<f64>,
    /// Force the rope put on the robot over the last step, N, world frame.
    force_on_robot_world_n: Vector3<f64>,
    /// Inverse effective mass of the attachment in the last step, 1/kg.
    inverse_mass_per_kg: Matrix3<f64>,
}

/// The rig: parameters, resolved laws and state.
#[derive(Debug, Clone)]
pub struct Rig {
    params: RigParams,
    tensioner: Tensioner,
    /// Effective moving mass of the tensioner along the rope, kg.
    mass_kg: f64,
    /// Rope axial stiffness, N (`None`: inextensible).
    ea_n: Option<f64>,
    /// Unstretched rope length from tensioner to attachment, m.
    unstretched_length_m: f64,
    /// Guide friction coefficient (0 when switched off).
    friction_coefficient: f64,
    /// The gantry's parameters as stepped (operator push noise 0 when
    /// `switches.operator_noise` is off).
    gantry_params: GantryParams,
    /// Sub-step, s.
    substep_s: f64,
    spring: SpringState,
    gantry: GantryState,
    exit_height_m: f64,
    force_on_gantry_xy_n: Vector2<f64>,
    slack: bool,
    end_stop: Option<EndStopSide>,
    last_step: Option<LastStep>,
    /// The active offload's winch (`offload = "active"` only).
    winch: Option<ActiveWinch>,
}

/// The robot end of the rope over one step, as the rig integrates it: the
/// rope direction and, along it, the length, its rate, the robot's own
/// acceleration and its inverse mass.
#[derive(Debug, Clone, Copy)]
struct RobotEnd {
    /// Robot-side rope length ρ, m.
    length_m: f64,
    /// dρ/dt, m/s.
    rate_mps: f64,
    /// d²ρ/dt² without the rope's pull and without the exit's acceleration:
    /// the robot's own acceleration along the rope plus the centripetal
    /// |v⊥|²/ρ, m/s².
    free_accel_mps2: f64,
    /// Inverse mass of the attachment along the rope, ûᵀ W û, 1/kg.
    inverse_mass_per_kg: f64,
}

impl Rig {
    /// A rig at static equilibrium with the attachment at `attachment_world_m`:
    /// the guide exit `mount.mount_height_m` above it, offset horizontally by
    /// `gantry.initial_offset_m` (with `switches.gantry_lag` off or the ideal
    /// offload straight above it), the rope pre-tensioned to the tensioner's
    /// static pull. `seed` (the scenario's `sim.seed`) seeds every random draw
    /// of the rig (the operator's push noise): the same parameters, inputs and
    /// seed give bit-identical outputs.
    pub fn new(
        params: RigParams,
        attachment_world_m: Vector3<f64>,
        seed: u64,
    ) -> Result<Rig, RigError> {
        params.validate()?;
        for (i, name) in ["x", "y", "z"].iter().enumerate() {
            check_input_finite(&format!("attachment_world_m.{name}"), attachment_world_m[i])?;
        }
        let sw = &params.switches;
        let (tensioner, mass_kg, x0_m) =
            match params.offload {
                OffloadKind::Springs => {
                    let law = SpringLaw::new(&params.spring, sw.spring_trend, sw.spring_hysteresis);
                    let mass_kg = if sw.parasitic_mass {
                        params.spring.effective_mass_kg.max(MASS_FLOOR_KG)
                    } else {
                        MASS_FLOOR_KG
                    };
                    (
                        Tensioner::Springs(law),
                        mass_kg,
                        params.spring.start_extension_m,
                    )
                }
                OffloadKind::Counterweight => {
                    let cw = &params.counterweight;
                    let mass_kg = if sw.parasitic_mass {
                        cw.effective_mass_kg()
                    } else {
                        cw.mass_kg
                    };
                    let tensioner = Tensioner::Counterweight {
                        weight_n: cw.weight_n(),
                        friction_n: if sw.spring_hysteresis {
                            cw.friction_n
                        } else {
                            0.0
                        },
                        smoothing_mps: cw.friction_smoothing_mps,
                        rise_max_m: cw.rise_max_m,
                        fall_max_m: cw.fall_max_m,
                        stop_stiffness_n_per_m: params.spring.end_stop_stiffness_n_per_m,
                        stop_damping_ns_per_m: params.spring.end_stop_damping_ns_per_m,
                    };
                    (tensioner, mass_kg, 0.0)
                }
                OffloadKind::Active => {
                    let force_n = params.tension_control.set_point_n.ok_or_else(|| {
                        RigError::Inconsistent {
                            field: "tension_control.set_point_n".into(),
                            reason: "not configured: the active offload needs a tension set point \
                                 (the coupled simulation sets it from the robot as rigged)"
                                .into(),
                        }
                    })?;
                    // the drum's and the rotor's inertia along the rope
                    // (winch::effective_mass_kg): the active rig's parasitic mass
                    let mass_kg = if sw.parasitic_mass {
                        params.winch.effective_mass_kg().max(MASS_FLOOR_KG)
                    } else {
                        MASS_FLOOR_KG
                    };
                    (Tensioner::Active { force_n }, mass_kg, 0.0)
                }
                OffloadKind::Ideal => {
                    let force_n = params.spring.rated_total_force_n();
                    (
                        Tensioner::Ideal { force_n },
                        MASS_FLOOR_KG,
                        params.spring.start_extension_m,
                    )
                }
            };
        let height_m = params.mount.mount_height_m;
        let offset_m = if sw.gantry_lag && params.offload != OffloadKind::Ideal {
            Vector2::from(params.gantry.initial_offset_m)
        } else {
            Vector2::zeros()
        };
        let exit_m = Vector3::new(
            attachment_world_m.x + offset_m.x,
            attachment_world_m.y + offset_m.y,
            attachment_world_m.z + height_m,
        );
        let robot_length_m = if sw.off_vertical {
            (attachment_world_m - exit_m).norm()
        } else {
            height_m
        };
        let geometric_length_m = params.guide.route_length_m - x0_m + robot_length_m;
        let (t0_n, _, _, _) = tensioner.pull(x0_m, 0.0);
        let ea_n = sw.rope_elasticity.then_some(params.rope.ea_n);
        let unstretched_length_m = match ea_n {
            Some(ea_n) => geometric_length_m * ea_n / (ea_n + t0_n),
            None => geometric_length_m,
        };
        let k_max_n_per_m =
            ea_n.map_or(0.0, |ea| ea / unstretched_length_m) + tensioner.stop_stiffness_n_per_m();
        let period_s = std::f64::consts::TAU * (mass_kg / k_max_n_per_m).sqrt();
        let mut substep_s = (period_s / 50.0).clamp(1.0e-4, 1.0e-3);
        let winch = match tensioner {
            Tensioner::Active { force_n } => {
                // at least one sub-step per controller sample
                substep_s = substep_s.min(params.tension_control.period_s());
                Some(ActiveWinch {
                    params: params.winch.clone(),
                    controller: TensionController::new(
                        &params.tension_control,
                        force_n,
                        mass_kg,
                        sw.control_delay,
                    ),
                    load_cell: LoadCell::new(
                        &params.load_cell,
                        sw.load_cell_noise,
                        sw.load_cell_offset,
                        sw.load_cell_filter,
                        seed,
                    ),
                    feedforward: params.tension_control.rope_feedforward,
                    position: params.load_cell.position,
                    current_lag: sw.current_loop_lag,
                    saturation: sw.motor_saturation,
                    force_n,
                    saturated: false,
                    tension_n: force_n,
                    measured_n: force_n,
                    last_rope_rate_mps: None,
                    energy_drawn_j: 0.0,
                    saturated_s: 0.0,
                    saturations: 0,
                })
            }
            _ => None,
        };
        let friction_coefficient = if sw.guide_friction {
            params.guide.friction_coefficient
        } else {
            0.0
        };
        let mut gantry_params = params.gantry.clone();
        if !sw.operator_noise {
            gantry_params.operator.noise_std_mps = 0.0;
        }
        Ok(Rig {
            tensioner,
            mass_kg,
            ea_n,
            unstretched_length_m,
            friction_coefficient,
            gantry_params,
            substep_s,
            spring: SpringState {
                extension_m: x0_m,
                velocity_mps: 0.0,
            },
            gantry: GantryState::at_rest(exit_m.xy(), seed),
            exit_height_m: exit_m.z,
            force_on_gantry_xy_n: Vector2::zeros(),
            slack: false,
            end_stop: None,
            last_step: None,
            winch,
            params,
        })
    }

    /// The active offload's tension set point, N (`None` for another
    /// offload).
    pub fn tension_set_point_n(&self) -> Option<f64> {
        self.winch.as_ref().map(|w| w.controller.set_point_n())
    }

    /// Change the active offload's tension set point (a step of the set
    /// point), N. An error for another offload or a set point outside
    /// (0, 1e4] N.
    pub fn set_tension_set_point_n(&mut self, set_point_n: f64) -> Result<(), RigError> {
        let Some(winch) = self.winch.as_mut() else {
            return Err(RigError::BadInput {
                input: "set_point_n".into(),
                value: set_point_n,
                allowed: "a set point for `offload = \"active\"` only".into(),
            });
        };
        if !(set_point_n.is_finite() && set_point_n > 0.0 && set_point_n <= 1.0e4) {
            return Err(RigError::BadInput {
                input: "set_point_n".into(),
                value: set_point_n,
                allowed: "(0, 10000] N".into(),
            });
        }
        winch.controller.set_set_point_n(set_point_n);
        Ok(())
    }

    /// The parameters the rig was built from.
    pub fn params(&self) -> &RigParams {
        &self.params
    }

    /// The tensioner's state (spring extension and rate).
    pub fn spring_state(&self) -> &SpringState {
        &self.spring
    }

    /// The gantry's state.
    pub fn gantry_state(&self) -> &GantryState {
        &self.gantry
    }

    /// The internal sub-step, s.
    pub fn substep_s(&self) -> f64 {
        self.substep_s
    }

    /// Unstretched rope length from the tensioner to the attachment, m.
    pub fn unstretched_rope_length_m(&self) -> f64 {
        self.unstretched_length_m
    }

    /// Effective moving mass of the tensioner along the rope, kg (with
    /// `switches.parasitic_mass` off the numerical floor [`MASS_FLOOR_KG`]).
    pub fn tensioner_mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// Position of the guide exit, m, world frame.
    pub fn guide_exit_world_m(&self) -> Vector3<f64> {
        Vector3::new(
            self.gantry.position_m.x,
            self.gantry.position_m.y,
            self.exit_height_m,
        )
    }

    /// The robot-side rope length ρ and its unit direction `û` from the exit
    /// to the attachment: the straight rope with `switches.off_vertical` on;
    /// with it off the rope is taken as vertical (ρ the height of the exit
    /// above the attachment, `û` = −z), so that the vertical force the robot
    /// then feels is the gradient of the rope's potential `T ρ`.
    pub fn robot_side_rope(&self, attachment_world_m: &Vector3<f64>) -> (f64, Vector3<f64>) {
        let exit_m = self.guide_exit_world_m();
        if self.params.switches.off_vertical {
            let d = attachment_world_m - exit_m;
            let length_m = d.norm();
            (length_m, d / length_m)
        } else {
            (exit_m.z - attachment_world_m.z, -Vector3::z())
        }
    }

    /// Advance the rig over one step of `dt_s` from an attachment whose motion
    /// is prescribed: [`Self::step_with`] with [`Attachment::prescribed`].
    pub fn step(
        &mut self,
        dt_s: f64,
        attachment_world_m: Vector3<f64>,
        attachment_vel_world_mps: Vector3<f64>,
    ) -> Result<RigOutput, RigError> {
        self.step_with(
            dt_s,
            &Attachment::prescribed(attachment_world_m, attachment_vel_world_mps),
        )
    }

    /// Advance the rig from t to t + dt, the attachment's state at t given.
    ///
    /// Over the step the rope's robot end moves along the rope direction
    /// `û(t)` as a point of inverse mass `ûᵀ W û` under the robot's own
    /// acceleration and the robot-side tension, both ends and the coils
    /// integrated together (backward Euler sub-steps); the robot's own
    /// acceleration is the last step's measured one less what the rope gave
    /// it, `(v(t) − v(t − dt))/dt − W F` (at the first step the robot is taken
    /// as held still by the rope's static pull). The robot is to receive the
    /// returned [`RigOutput::force_on_robot_world_n`], the step's mean tension
    /// along `û(t)`, for the whole step; the next call reads its true state.
    /// With the inextensible rope the coils are set at the start of each step
    /// to the length and rate of the rope that the robot's state gives.
    pub fn step_with(&mut self, dt_s: f64, attachment: &Attachment) -> Result<RigOutput, RigError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0) {
            return Err(RigError::BadInput {
                input: "dt_s".into(),
                value: dt_s,
                allowed: "greater than 0 and at most 1 s".into(),
            });
        }
        let p = attachment.position_world_m;
        let v = attachment.velocity_world_mps;
        let w = attachment.inverse_mass_per_kg;
        for (i, name) in ["x", "y", "z"].iter().enumerate() {
            check_input_finite(&format!("attachment_world_m.{name}"), p[i])?;
            check_input_finite(&format!("attachment_vel_world_mps.{name}"), v[i])?;
        }
        for (i, x) in w.iter().enumerate() {
            check_input_finite(&format!("inverse_mass_per_kg[{i}]"), *x)?;
        }
        if let Some(i) = (0..3).find(|&i| w[(i, i)] < 0.0) {
            return Err(RigError::BadInput {
                input: format!("inverse_mass_per_kg[({i}, {i})]"),
                value: w[(i, i)],
                allowed: "at least 0 (an inverse mass)".into(),
            });
        }
        if p.z >= self.exit_height_m {
            return Err(RigError::BadInput {
                input: "attachment_world_m.z".into(),
                value: p.z,
                allowed: format!("below the guide exit at {} m", self.exit_height_m),
            });
        }
        let mut events = Vec::new();
        let exit_m = self.guide_exit_world_m();
        let gantry_position_m = self.gantry.position_m;
        let gantry_velocity_mps = self.gantry.velocity_mps;
        let substeps = (dt_s / self.substep_s).ceil().max(1.0);
        let h_s = dt_s / substeps;
        let n = substeps as usize;
        let ideal = matches!(self.tensioner, Tensioner::Ideal { .. });
        let (length_m, dir) = self.robot_side_rope(&p);
        let exit_vel_mps = Vector3::new(gantry_velocity_mps.x, gantry_velocity_mps.y, 0.0);
        let rel_vel_mps = v - exit_vel_mps;
        let rate_mps = dir.dot(&rel_vel_mps);
        let centripetal_mps2 = if self.params.switches.off_vertical {
            (rel_vel_mps - dir * rate_mps).norm_squared() / length_m
        } else {
            0.0
        };
        let own_accel_mps2 = match &self.last_step {
            Some(last) => {
                (v - last.velocity_world_mps) / dt_s
                    - last.inverse_mass_per_kg * last.force_on_robot_world_n
            }
            // held still by the static pull −T0 û until now
            None => w * dir * self.tensioner.pull(self.spring.extension_m, 0.0).0,
        };
        let mut end = RobotEnd {
            length_m,
            rate_mps,
            free_accel_mps2: dir.dot(&own_accel_mps2) + centripetal_mps2,
            inverse_mass_per_kg: dir.dot(&(w * dir)).max(0.0),
        };
        if self.ea_n.is_none() && !self.slack && !ideal {
            // the inextensible rope's coils sit where the robot's rope end puts them
            self.spring = SpringState {
                extension_m: self.params.guide.route_length_m + length_m
                    - self.unstretched_length_m,
                velocity_mps: rate_mps,
            };
        }
        let spring_at_start = self.spring.clone();
        // Each mean is first + Σ (x − first) / n, exact for a constant.
        let mut first: Option<(f64, f64)> = None;
        let (mut tension_spring_dev_n, mut tension_robot_dev_n) = (0.0, 0.0);
        let mut exit_rate_mps = dir.dot(&exit_vel_mps);
        let mut winch_power_sum_w = 0.0;
        for i in 1..=n {
            let attach_m = p + v * (i as f64 * h_s);
            self.step_gantry(h_s, &attach_m, &v, &mut events);
            let exit_i_m = self.guide_exit_world_m();
            let exit_rate_i_mps = dir.dot(&Vector3::new(
                self.gantry.velocity_mps.x,
                self.gantry.velocity_mps.y,
                0.0,
            ));
            let (tension_spring_n, tension_robot_n) = if ideal {
                let Tensioner::Ideal { force_n } = self.tensioner else {
                    unreachable!("ideal tensioner")
                };
                (force_n, force_n)
            } else {
                let deflection_rad = if self.params.switches.off_vertical {
                    rope_angle_from_vertical_rad(&attach_m, &exit_i_m)
                } else {
                    0.0
                };
                let wrap_rad =
                    total_wrap_rad(self.params.guide.bend_wrap_total_rad(), deflection_rad);
                // the exit's own change of velocity along the rope this sub-step
                let exit_dv_mps = exit_rate_i_mps - exit_rate_mps;
                if let Some(winch) = self.winch.as_mut() {
                    let force_n = winch.before_substep(
                        h_s,
                        self.spring.velocity_mps,
                        end.rate_mps,
                        &mut events,
                    );
                    self.tensioner = Tensioner::Active { force_n };
                }
                let tensions =
                    self.step_tensioner(h_s, &mut end, exit_dv_mps, wrap_rad, &mut events)?;
                if let Some(winch) = self.winch.as_mut() {
                    winch_power_sum_w +=
                        winch.after_substep(h_s, tensions, self.spring.velocity_mps);
                }
                tensions
            };
            exit_rate_mps = exit_rate_i_mps;
            self.force_on_gantry_xy_n = if self.params.switches.off_vertical && !ideal {
                let d = attach_m - exit_i_m;
                d.xy() * (tension_robot_n / d.norm())
            } else {
                Vector2::zeros()
            };
            let (ts0, tr0) = *first.get_or_insert((tension_spring_n, tension_robot_n));
            tension_spring_dev_n += tension_spring_n - ts0;
            tension_robot_dev_n += tension_robot_n - tr0;
        }
        let (ts0, tr0) = first.unwrap_or((0.0, 0.0));
        let tension_spring_n = ts0 + tension_spring_dev_n / substeps;
        let tension_robot_n = tr0 + tension_robot_dev_n / substeps;
        let force_on_robot_n = if self.params.switches.off_vertical && !ideal {
            rope_force_on_attachment_n(tension_robot_n, &p, &exit_m)
        } else {
            Vector3::new(0.0, 0.0, tension_robot_n)
        };
        if !(tension_robot_n.is_finite() && force_on_robot_n.iter().all(|f| f.is_finite())) {
            return Err(RigError::Diverged {
                detail: format!(
                    "rope tension {tension_robot_n} N at extension {} m",
                    self.spring.extension_m
                ),
            });
        }
        self.last_step = Some(LastStep {
            velocity_world_mps: v,
            force_on_robot_world_n: force_on_robot_n,
            inverse_mass_per_kg: w,
        });
        let radial_offset_m = (p - exit_m).xy().norm();
        Ok(RigOutput {
            force_on_robot_world_n: force_on_robot_n,
            force_on_gantry_world_n: -force_on_robot_n,
            tension_robot_side_n: tension_robot_n,
            tension_spring_side_n: tension_spring_n,
            spring_extension_m: spring_at_start.extension_m,
            spring_velocity_mps: spring_at_start.velocity_mps,
            rope_angle_rad: rope_angle_from_vertical_rad(&p, &exit_m),
            radial_offset_m,
            radial_error_n: force_on_robot_n.xy().norm(),
            vertical_error_n: tension_robot_n - force_on_robot_n.z,
            guide_exit_world_m: exit_m,
            gantry_position_m,
            gantry_velocity_mps,
            rope_slack: self.slack,
            at_end_stop: self.end_stop,
            winch: self
                .winch
                .as_ref()
                .map(|w| w.output(winch_power_sum_w / substeps)),
            events,
        })
    }

    /// Move the gantry by one sub-step, or keep it above the attachment.
    fn step_gantry(
        &mut self,
        h_s: f64,
        attach_m: &Vector3<f64>,
        attach_vel_mps: &Vector3<f64>,
        events: &mut Vec<RigEvent>,
    ) {
        if !self.params.switches.gantry_lag || self.params.offload == OffloadKind::Ideal {
            self.gantry.position_m = attach_m.xy();
            self.gantry.velocity_mps = attach_vel_mps.xy();
            self.gantry.time_s += h_s;
            return;
        }
        if self.params.gantry.mode == FollowMode::Fixed {
            self.gantry.time_s += h_s;
            return;
        }
        let offset_m = attach_m.xy() - self.gantry.position_m;
        let reached = step_gantry(
            &self.gantry_params,
            &mut self.gantry,
            h_s,
            &self.force_on_gantry_xy_n,
            &offset_m,
            &attach_vel_mps.xy(),
        );
        for limit in reached {
            events.push(RigEvent::TravelLimit {
                limit,
                position_m: [self.gantry.position_m.x, self.gantry.position_m.y],
            });
        }
    }

    /// One backward-Euler sub-step of the tensioner coordinate and the rope's
    /// robot end together: `m (ẋ₁ − ẋ₀) = h (T − F_pull(x₁, ẋ₁))` and
    /// `ρ̇₁ − ρ̇₀ = h (a − w T_robot) − Δv_exit`, `T_robot = T e^(μφ tanh(ẋ₁/v_s))`.
    /// Returns the spring-side and robot-side tensions at the end of the
    /// sub-step and advances `end`.
    fn step_tensioner(
        &mut self,
        h_s: f64,
        end: &mut RobotEnd,
        exit_dv_mps: f64,
        wrap_rad: f64,
        events: &mut Vec<RigEvent>,
    ) -> Result<(f64, f64), RigError> {
        let x0 = self.spring.extension_m;
        let v0 = self.spring.velocity_mps;
        let m = self.mass_kg;
        let route_m = self.params.guide.route_length_m;
        let l0 = self.unstretched_length_m;
        let rho0 = end.length_m;
        let w = end.inverse_mass_per_kg;
        // the robot end's rate at the end of the sub-step without the rope
        let free_rate = end.rate_mps + h_s * end.free_accel_mps2 - exit_dv_mps;
        let mu = self.friction_coefficient;
        let smoothing_mps = self.params.guide.direction_smoothing_mps;
        // robot-side tension per unit spring-side tension (capstan)
        let capstan = |v1: f64| robot_side_tension_n(1.0, mu, wrap_rad, v1, smoothing_mps);
        let tensioner = &self.tensioner;
        // (ẋ₁, ρ̇₁, T)
        let (v1, rate1, tension_n) = match self.ea_n {
            Some(ea_n) => {
                let c = self.params.rope.damping_ns_per_m;
                let k = ea_n / l0;
                let b = k * h_s + c;
                let stretch0 = route_m - x0 + rho0 - l0;
                // T, ρ̇₁ and −dT/dv1 once the coils move at v1, the robot end
                // eliminated: T = k (s₀ + h (ρ̇₁ − v1)) + c (ρ̇₁ − v1) with
                // ρ̇₁ = ρ̇_free − h w e T (the capstan factor e's own slope is
                // left out of the derivative; the solve is safeguarded).
                let taut = |v1: f64| {
                    let e = capstan(v1);
                    let t = (k * stretch0 + b * (free_rate - v1)) / (1.0 + b * h_s * w * e);
                    let rate1 = free_rate - h_s * w * e * t;
                    if t > 0.0 && stretch0 + h_s * (rate1 - v1) > 0.0 {
                        (t, rate1, b / (1.0 + b * h_s * w * e))
                    } else {
                        (0.0, free_rate, 0.0)
                    }
                };
                // g(v1) = m (v1 − v0) − h (T − P), increasing in v1.
                let residual = |v1: f64| {
                    let (t, _, minus_dt_dv) = taut(v1);
                    let (p, p_x, p_v, _) = tensioner.pull(x0 + h_s * v1, v1);
                    (
                        m * (v1 - v0) - h_s * (t - p),
                        m + h_s * (minus_dt_dv + p_x * h_s + p_v),
                    )
                };
                let v1 = solve_increasing(residual, v0)?;
                let (t, rate1, _) = taut(v1);
                (v1, rate1, t)
            }
            None => {
                // Inextensible rope: free motion of both ends unless the coils
                // would need x < x_geo = D + ρ − L0.
                let free = |v1: f64| {
                    let (p, p_x, p_v, _) = tensioner.pull(x0 + h_s * v1, v1);
                    (m * (v1 - v0) + h_s * p, m + h_s * (p_x * h_s + p_v))
                };
                let v_free = solve_increasing(free, v0)?;
                let x_geo = |rate1: f64| route_m + rho0 + h_s * rate1 - l0;
                if x0 + h_s * v_free >= x_geo(free_rate) {
                    (v_free, free_rate, 0.0)
                } else {
                    // taut: the coils follow the robot end, ẋ₁ = (x_geo − x₀)/h;
                    // T = m (ẋ₁ − ẋ₀)/h + P, and ρ̇₁ = ρ̇_free − h w T_robot.
                    let tension = |rate1: f64| {
                        let v1 = (x_geo(rate1) - x0) / h_s;
                        let (p, p_x, p_v, _) = tensioner.pull(x0 + h_s * v1, v1);
                        (v1, m * (v1 - v0) / h_s + p, m / h_s + p_x * h_s + p_v)
                    };
                    let residual = |rate1: f64| {
                        let (v1, t, dt_dr) = tension(rate1);
                        let e = capstan(v1);
                        (
                            rate1 - free_rate + h_s * w * e * t,
                            1.0 + h_s * w * e * dt_dr,
                        )
                    };
                    let rate1 = solve_increasing(residual, free_rate)?;
                    let (v1, t, _) = tension(rate1);
                    (v1, rate1, t.max(0.0))
                }
            }
        };
        let x1 = x0 + h_s * v1;
        if !(x1.is_finite() && v1.is_finite() && rate1.is_finite() && tension_n.is_finite()) {
            return Err(RigError::Diverged {
                detail: format!("tensioner state x = {x1} m, v = {v1} m/s, rope rate {rate1} m/s"),
            });
        }
        self.spring = SpringState {
            extension_m: x1,
            velocity_mps: v1,
        };
        end.rate_mps = rate1;
        end.length_m = rho0 + h_s * rate1;
        let x_geo = route_m + end.length_m - l0;
        let slack = x1 > x_geo + 1e-12 && tension_n == 0.0;
        if slack && !self.slack {
            events.push(RigEvent::Slack { extension_m: x1 });
        }
        self.slack = slack;
        let (_, _, _, side) = self.tensioner.pull(x1, v1);
        if let Some(side) = side
            && self.end_stop != Some(side)
        {
            events.push(RigEvent::EndStop {
                side,
                extension_m: x1,
            });
        }
        self.end_stop = side;
        Ok((tension_n, tension_n * capstan(v1)))
    }
}

/// Root of a scalar function that increases in its argument, by Newton's
/// method safeguarded with bisection. `f` returns `(g, dg/dv)`. Returns the
/// iterate where `|g| < 1e-12`, or the bracket's midpoint once it is
/// narrower than 1e-13 (relative).
fn solve_increasing(f: impl Fn(f64) -> (f64, f64), guess: f64) -> Result<f64, RigError> {
    // Bracket the root.
    let (g0, _) = f(guess);
    if g0 == 0.0 {
        return Ok(guess);
    }
    let mut step = 1e-3_f64.max(guess.abs() * 1e-3);
    let (mut lo, mut hi) = (guess, guess);
    if g0 > 0.0 {
        loop {
            lo -= step;
            if f(lo).0 <= 0.0 {
                break;
            }
            hi = lo;
            step *= 4.0;
            if step > 1e9 {
                return Err(RigError::Diverged {
                    detail: format!("no bracket for tensioner velocity below {guess} m/s"),
                });
            }
        }
    } else {
        loop {
            hi += step;
            if f(hi).0 >= 0.0 {
                break;
            }
            lo = hi;
            step *= 4.0;
            if step > 1e9 {
                return Err(RigError::Diverged {
                    detail: format!("no bracket for tensioner velocity above {guess} m/s"),
                });
            }
        }
    }
    let mut v = 0.5 * (lo + hi);
    for _ in 0..100 {
        let (g, dg) = f(v);
        // converged at v itself (not at the next iterate, which a bisection
        // fallback may put anywhere in the bracket)
        if g.abs() < 1e-12 {
            return Ok(v);
        }
        if g > 0.0 {
            hi = v;
        } else {
            lo = v;
        }
        let newton = v - g / dg;
        v = if dg > 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if (hi - lo) < 1e-13 * (1.0 + v.abs()) {
            return Ok(v);
        }
    }
    Ok(v)
}
