//! The whole rig as one engine-independent force element.
//!
//! [`Rig`] couples the tensioner (spring pack or counterweight), the rope, the
//! guide and the gantry. The coupled simulation calls [`Rig::step`] once per
//! physics step with the attachment point's position and velocity, and applies
//! [`RigOutput::force_on_robot_world_n`] to the robot.
//!
//! Model (see `docs/rig-models.md`): the tensioner has one coordinate `x`
//! (spring extension or counterweight payout) with effective mass `m`:
//! `m ẍ = T(x, ẋ) − F_pull(x, ẋ)`, with the rope's spring-side tension
//! `T = max(0, EA (ℓ − L0)/L0 + c ℓ')`, `ℓ = D − x + |p_attach − p_exit|`.
//! Across the guide `T_robot = T e^(μ φ tanh(ẋ / v_s))`; the robot feels
//! `T_robot` along the rope, the gantry the opposite force.
//!
//! Integration: backward Euler on `(x, ẋ)` with a safeguarded Newton solve per
//! sub-step; sub-step `h = clamp(T_min / 50, 0.1 ms, 1 ms)` with `T_min` the
//! shortest period `2π √(m / (EA/L0 + k_stop))`. Backward Euler is
//! unconditionally stable for this stiff 1-DOF system; the sub-step bounds
//! its numerical damping (≈ ω h / 2 per radian) at physical masses. The gantry
//! is advanced explicitly in the same sub-steps with the previous sub-step's
//! rope force (its coupling is soft: `T/h` ≈ 60 N/m against 40 kg).

use crate::counterweight::counterweight_pull_n;
use crate::error::{RigError, check_input_finite};
use crate::gantry::{FollowMode, GantryParams, GantryState, TravelLimit, step_gantry};
use crate::guide::{robot_side_tension_n, total_wrap_rad};
use crate::off_vertical::rope_angle_from_vertical_rad;
use crate::params::{OffloadKind, RigParams};
use crate::rope::rope_tension_n;
use crate::spring::{EndStopSide, SpringLaw, SpringState, end_stop_force_n};
use nalgebra::{Vector2, Vector3};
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
            RigEvent::TravelLimit { limit, position_m } => write!(
                f,
                "gantry reached travel limit {limit:?} at ({:.3}, {:.3}) m",
                position_m[0], position_m[1]
            ),
        }
    }
}

/// What the rig does in one step (values at the end of the step).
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
    /// Events whose onset happened during this step.
    pub events: Vec<RigEvent>,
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
            Tensioner::Ideal { force_n } => (*force_n, 0.0, 0.0, None),
        }
    }

    fn stop_stiffness_n_per_m(&self) -> f64 {
        match self {
            Tensioner::Springs(law) => law.end_stop_stiffness_n_per_m,
            Tensioner::Counterweight {
                stop_stiffness_n_per_m,
                ..
            } => *stop_stiffness_n_per_m,
            Tensioner::Ideal { .. } => 0.0,
        }
    }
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
    attachment_m: Vector3<f64>,
    force_on_gantry_xy_n: Vector2<f64>,
    slack: bool,
    end_stop: Option<EndStopSide>,
}

impl Rig {
    /// A rig at static equilibrium with the attachment at `attachment_world_m`:
    /// the gantry above the attachment, the guide exit `mount.mount_height_m`
    /// above it, the rope pre-tensioned to the tensioner's static pull.
    /// `seed` (the scenario's `sim.seed`) seeds every random draw of the rig
    /// (the operator's push noise): the same parameters, inputs and seed give
    /// bit-identical outputs.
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
        let (tensioner, mass_kg, x0_m) = match params.offload {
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
        let geometric_length_m = params.guide.route_length_m - x0_m + height_m;
        let (t0_n, _, _, _) = tensioner.pull(x0_m, 0.0);
        let ea_n = sw.rope_elasticity.then_some(params.rope.ea_n);
        let unstretched_length_m = match ea_n {
            Some(ea_n) => geometric_length_m * ea_n / (ea_n + t0_n),
            None => geometric_length_m,
        };
        let k_max_n_per_m =
            ea_n.map_or(0.0, |ea| ea / unstretched_length_m) + tensioner.stop_stiffness_n_per_m();
        let period_s = std::f64::consts::TAU * (mass_kg / k_max_n_per_m).sqrt();
        let substep_s = (period_s / 50.0).clamp(1.0e-4, 1.0e-3);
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
            gantry: GantryState::at_rest(attachment_world_m.xy(), seed),
            exit_height_m: attachment_world_m.z + height_m,
            attachment_m: attachment_world_m,
            force_on_gantry_xy_n: Vector2::zeros(),
            slack: false,
            end_stop: None,
            params,
        })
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

    /// Position of the guide exit, m, world frame.
    pub fn guide_exit_world_m(&self) -> Vector3<f64> {
        Vector3::new(
            self.gantry.position_m.x,
            self.gantry.position_m.y,
            self.exit_height_m,
        )
    }

    /// Advance the rig by `dt_s` to the attachment state given at the end of
    /// the step (positions are interpolated linearly inside the step). Forces and
    /// tensions in the output are the last sub-step's with the elastic rope, the
    /// sub-steps' means (the impulse passed, divided by `dt_s`) with the
    /// inextensible one; positions and velocities are end-of-step.
    pub fn step(
        &mut self,
        dt_s: f64,
        attachment_world_m: Vector3<f64>,
        attachment_vel_world_mps: Vector3<f64>,
    ) -> Result<RigOutput, RigError> {
        if !(dt_s.is_finite() && dt_s > 0.0 && dt_s <= 1.0) {
            return Err(RigError::BadInput {
                input: "dt_s".into(),
                value: dt_s,
                allowed: "greater than 0 and at most 1 s".into(),
            });
        }
        for (i, name) in ["x", "y", "z"].iter().enumerate() {
            check_input_finite(&format!("attachment_world_m.{name}"), attachment_world_m[i])?;
            check_input_finite(
                &format!("attachment_vel_world_mps.{name}"),
                attachment_vel_world_mps[i],
            )?;
        }
        if attachment_world_m.z >= self.exit_height_m {
            return Err(RigError::BadInput {
                input: "attachment_world_m.z".into(),
                value: attachment_world_m.z,
                allowed: format!("below the guide exit at {} m", self.exit_height_m),
            });
        }
        let mut events = Vec::new();
        let start_m = self.attachment_m;
        let substeps = (dt_s / self.substep_s).ceil().max(1.0);
        let h_s = dt_s / substeps;
        let n = substeps as usize;
        // The force on the robot, which holds it for its whole step: with the
        // elastic rope, the last sub-step's (backward-Euler) force, whose
        // end-of-step evaluation keeps the stiff rope–robot coupling stable (the
        // sub-steps' mean lags by half a step and pumps the rope's ringing:
        // tried, it grew ±25 N within 2 s on the hanging robot). With the
        // inextensible rope the coils are slaved to the attachment and their
        // whole velocity change falls into the first sub-step (the attachment is
        // interpolated linearly), so only the sub-steps' mean, the impulse passed
        // divided by dt, carries the coils' inertia m·Δv/dt to the robot; it is
        // an explicit added mass, stable while the coils are lighter than the
        // robot. Each mean is first + Σ (x − first) / n, exact for a constant.
        let mut first: Option<(f64, f64, Vector3<f64>)> = None;
        let mut tension_spring_dev_n = 0.0;
        let mut tension_robot_dev_n = 0.0;
        let mut force_on_robot_dev_n = Vector3::zeros();
        let mut last = (0.0, 0.0, Vector3::zeros());
        for i in 1..=n {
            let attach_m = start_m + (attachment_world_m - start_m) * (i as f64 / substeps);
            self.step_gantry(h_s, &attach_m, &attachment_vel_world_mps, &mut events);
            let exit_m = self.guide_exit_world_m();
            let exit_vel_mps =
                Vector3::new(self.gantry.velocity_mps.x, self.gantry.velocity_mps.y, 0.0);
            let exit_to_attach = attach_m - exit_m;
            let robot_length_m = exit_to_attach.norm();
            let robot_length_rate_mps =
                exit_to_attach.dot(&(attachment_vel_world_mps - exit_vel_mps)) / robot_length_m;
            let deflection_rad = if self.params.switches.off_vertical {
                rope_angle_from_vertical_rad(&attach_m, &exit_m)
            } else {
                0.0
            };
            let tension_spring_n = match self.tensioner {
                Tensioner::Ideal { force_n } => force_n,
                _ => {
                    self.step_tensioner(h_s, robot_length_m, robot_length_rate_mps, &mut events)?
                }
            };
            let tension_robot_n = match self.tensioner {
                Tensioner::Ideal { .. } => tension_spring_n,
                _ => robot_side_tension_n(
                    tension_spring_n,
                    self.friction_coefficient,
                    total_wrap_rad(self.params.guide.bend_wrap_total_rad(), deflection_rad),
                    self.spring.velocity_mps,
                    self.params.guide.direction_smoothing_mps,
                ),
            };
            let force_on_robot_n =
                if self.params.switches.off_vertical && self.params.offload != OffloadKind::Ideal {
                    -exit_to_attach * (tension_robot_n / robot_length_m)
                } else {
                    Vector3::new(0.0, 0.0, tension_robot_n)
                };
            self.force_on_gantry_xy_n = -force_on_robot_n.xy();
            let (ts0, tr0, f0) =
                *first.get_or_insert((tension_spring_n, tension_robot_n, force_on_robot_n));
            tension_spring_dev_n += tension_spring_n - ts0;
            tension_robot_dev_n += tension_robot_n - tr0;
            force_on_robot_dev_n += force_on_robot_n - f0;
            last = (tension_spring_n, tension_robot_n, force_on_robot_n);
        }
        let (tension_spring_n, tension_robot_n, force_on_robot_n) =
            if self.params.switches.rope_elasticity {
                last
            } else {
                let (ts0, tr0, f0) = first.unwrap_or(last);
                (
                    ts0 + tension_spring_dev_n / substeps,
                    tr0 + tension_robot_dev_n / substeps,
                    f0 + force_on_robot_dev_n / substeps,
                )
            };
        self.attachment_m = attachment_world_m;
        if !(tension_robot_n.is_finite() && force_on_robot_n.iter().all(|f| f.is_finite())) {
            return Err(RigError::Diverged {
                detail: format!(
                    "rope tension {tension_robot_n} N at extension {} m",
                    self.spring.extension_m
                ),
            });
        }
        let exit_m = self.guide_exit_world_m();
        let radial_offset_m = (attachment_world_m - exit_m).xy().norm();
        Ok(RigOutput {
            force_on_robot_world_n: force_on_robot_n,
            force_on_gantry_world_n: -force_on_robot_n,
            tension_robot_side_n: tension_robot_n,
            tension_spring_side_n: tension_spring_n,
            spring_extension_m: self.spring.extension_m,
            spring_velocity_mps: self.spring.velocity_mps,
            rope_angle_rad: rope_angle_from_vertical_rad(&attachment_world_m, &exit_m),
            radial_offset_m,
            radial_error_n: force_on_robot_n.xy().norm(),
            vertical_error_n: tension_robot_n - force_on_robot_n.z,
            guide_exit_world_m: exit_m,
            gantry_position_m: self.gantry.position_m,
            gantry_velocity_mps: self.gantry.velocity_mps,
            rope_slack: self.slack,
            at_end_stop: self.end_stop,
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

    /// Backward-Euler sub-step of the tensioner coordinate; returns the
    /// spring-side rope tension at the end of the sub-step.
    fn step_tensioner(
        &mut self,
        h_s: f64,
        robot_length_m: f64,
        robot_length_rate_mps: f64,
        events: &mut Vec<RigEvent>,
    ) -> Result<f64, RigError> {
        let x0 = self.spring.extension_m;
        let v0 = self.spring.velocity_mps;
        let m = self.mass_kg;
        let route_m = self.params.guide.route_length_m;
        let l0 = self.unstretched_length_m;
        // Extension at which the rope is exactly at its unstretched length.
        let x_geo = route_m + robot_length_m - l0;
        let tensioner = &self.tensioner;
        let (v1, tension_n) = match self.ea_n {
            Some(ea_n) => {
                let c = self.params.rope.damping_ns_per_m;
                let k = ea_n / l0;
                // Rope tension once the spring end moves at v1 over the sub-step.
                let tension_at = |v1: f64| {
                    let x1 = x0 + h_s * v1;
                    rope_tension_n(
                        ea_n,
                        c,
                        l0,
                        route_m - x1 + robot_length_m,
                        robot_length_rate_mps - v1,
                    )
                    .0
                };
                // Residual g(v1) = m (v1 − v0) − h (T − P), increasing in v1.
                let residual = |v1: f64| {
                    let x1 = x0 + h_s * v1;
                    let t = tension_at(v1);
                    let (p, p_x, p_v, _) = tensioner.pull(x1, v1);
                    let taut = t > 0.0;
                    let dt_dv = if taut { -(k * h_s + c) } else { 0.0 };
                    let g = m * (v1 - v0) - h_s * (t - p);
                    let dg = m - h_s * (dt_dv - (p_x * h_s + p_v));
                    (g, dg)
                };
                let v1 = solve_increasing(residual, v0)?;
                (v1, tension_at(v1))
            }
            None => {
                // Inextensible rope: free motion unless it would need x < x_geo.
                let free = |v1: f64| {
                    let (p, p_x, p_v, _) = tensioner.pull(x0 + h_s * v1, v1);
                    (m * (v1 - v0) + h_s * p, m + h_s * (p_x * h_s + p_v))
                };
                let v_free = solve_increasing(free, v0)?;
                if x0 + h_s * v_free < x_geo {
                    let v1 = (x_geo - x0) / h_s;
                    let (g, _) = free(v1);
                    (v1, (g / h_s).max(0.0))
                } else {
                    (v_free, 0.0)
                }
            }
        };
        let x1 = x0 + h_s * v1;
        if !(x1.is_finite() && v1.is_finite() && tension_n.is_finite()) {
            return Err(RigError::Diverged {
                detail: format!("tensioner state x = {x1} m, v = {v1} m/s"),
            });
        }
        self.spring = SpringState {
            extension_m: x1,
            velocity_mps: v1,
        };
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
        Ok(tension_n)
    }
}

/// Root of a scalar function that increases in its argument, by Newton's
/// method safeguarded with bisection. `f` returns `(g, dg/dv)`.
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
        if g == 0.0 {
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
        if (hi - lo) < 1e-13 * (1.0 + v.abs()) || g.abs() < 1e-12 {
            return Ok(v);
        }
    }
    Ok(v)
}
