//! [`RobotWorld`]: the robot as a floating-base articulation on a floor, stepped by
//! one of the engines of [`crate::engine`] behind the [`Engine`] interface:
//!
//! - [`ArticulationKind::Reduced`] (default): offload-twin's own reduced-coordinate
//!   engine ([`crate::engine::reduced`]): joints exact, one sparse mass-matrix
//!   factorisation per step, contacts and limits by projected Gauss–Seidel.
//! - [`ArticulationKind::ImpulseJoints`]: rapier, maximal coordinates, one rigid
//!   body per link held together by impulse-joint constraints
//!   ([`crate::engine::rapier`]).
//! - [`ArticulationKind::Multibody`]: rapier's reduced-coordinate multibody,
//!   joints exact by construction, slower (mass-matrix factorisation per substep).
//!
//! What does not depend on the engine lives here, once: the actuator and
//! joint-friction laws (turned into one [`JointDrive`] per joint and step), the
//! joint state (read from the engine once per step and cached), the external
//! forces of the next step, the reported joint torques, and the links' kinetic
//! energy and momentum.

use crate::actuator::{
    ActuatorError, ActuatorModel, ActuatorParams, JointCommand, friction_torque_nm,
    implicit_target_and_force, pd_torque_nm,
};
use crate::contact::ContactParams;
pub use crate::engine::FootContact;
use crate::engine::rapier::{RapierEngine, RapierJoints, RapierSettings};
use crate::engine::reduced::ReducedArticulation;
use crate::engine::{Engine, EngineError, EngineSetup, ExternalForce, JointDrive};
use crate::model::{JointActuation, ModelError, RobotModel};
use crate::range::{ParamRange, RangeError};
use nalgebra::{Isometry3, Matrix3, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors building or stepping a [`RobotWorld`].
#[derive(Debug, Error, PartialEq)]
pub enum WorldError {
    /// The model is unusable.
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Bad actuator parameters or command.
    #[error(transparent)]
    Actuator(#[from] ActuatorError),
    /// A parameter was out of range.
    #[error("world parameter {0}")]
    OutOfRange(#[from] RangeError),
    /// A joint's own actuation value (`Joint::actuation`) is out of range.
    #[error("joint `{joint}`: {name} = {value} is out of range (allowed: finite and >= 0)")]
    JointActuation {
        /// The joint.
        joint: String,
        /// Which value.
        name: &'static str,
        /// The value.
        value: f64,
    },
    /// A link with non-positive mass cannot be simulated.
    #[error(
        "link `{0}` has non-positive mass after merging fixed joints; load it through `urdf` to repair it"
    )]
    Massless(String),
    /// The simulation produced a non-finite state.
    #[error(
        "simulation unstable at step {step} (t = {time_s} s): non-finite state of link `{link}`"
    )]
    Unstable {
        /// Step index.
        step: u64,
        /// Simulated time (s).
        time_s: f64,
        /// Link whose state went non-finite.
        link: String,
    },
    /// An index was out of range.
    #[error("no link with index {0}")]
    NoLink(usize),
    /// The engine refused the model or a step, or does not offer a request.
    #[error(transparent)]
    Engine(#[from] EngineError),
}

/// Which engine steps the robot. Serde names: `reduced`, `impulse`, `multibody`
/// (`impulse_joints`, the robot crate's former name, is accepted as a
/// deprecated alias of `impulse`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ArticulationKind {
    /// rapier's reduced-coordinate multibody: joints hold exactly. About 4× slower
    /// than impulse joints (docs/robot-models.md).
    Multibody,
    /// Rigid bodies tied by rapier's impulse joints: joints are constraints solved
    /// with the contacts, and may drift slightly. It passes the same
    /// standing-torque fidelity tests as the multibody (within 1 %) at about 4×
    /// its speed (docs/robot-models.md).
    #[serde(rename = "impulse", alias = "impulse_joints")]
    ImpulseJoints,
    /// offload-twin's own reduced-coordinate engine ([`crate::engine::reduced`]),
    /// the default: joints exact, one sparse mass-matrix factorisation per step,
    /// floor contacts and joint limits by projected Gauss–Seidel; about 4× the
    /// speed of impulse joints (docs/simulation.md). Not rapier;
    /// `solver_iterations` and `stabilization_iterations` do not apply to it.
    #[default]
    Reduced,
}

impl ArticulationKind {
    /// The serde name (`reduced`, `impulse`, `multibody`).
    pub fn name(self) -> &'static str {
        match self {
            ArticulationKind::Multibody => "multibody",
            ArticulationKind::ImpulseJoints => "impulse",
            ArticulationKind::Reduced => "reduced",
        }
    }
}

/// Parameters of the simulated world.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldParams {
    /// Articulation kind, default the reduced engine.
    pub articulation: ArticulationKind,
    /// Physics step (s), default 0.002 (the prototype's); [`Self::DT_S`].
    pub dt_s: f64,
    /// Gravity in the world frame (m/s²), default (0, 0, −9.81); finite.
    pub gravity_mps2: [f64; 3],
    /// Whether the base is welded to the world (test stands, pendulums), default false.
    pub fixed_base: bool,
    /// Whether there is a floor at z = 0, default true.
    pub floor: bool,
    /// rapier's solver iterations per step, default 4 (rapier's default);
    /// [`Self::SOLVER_ITERATIONS`]. In rapier 0.36 each one is a substep of
    /// dt / n (TGS-soft). Not used by the reduced engine.
    pub solver_iterations: usize,
    /// rapier's unbiased (stabilization) solver passes per substep, default 2;
    /// [`Self::STABILIZATION_ITERATIONS`]. rapier solves friction only in these
    /// passes; with its default of 1 a multibody's contact friction (one coupled
    /// generalized-coordinate block) does not converge and the stance creeps
    /// (feet slide ≈ 2 cm/s, joints ≈ 0.05 rad/s after 10 s). 2 settles both
    /// articulations (docs/robot-models.md). Not used by the reduced engine.
    pub stabilization_iterations: usize,
    /// Actuators.
    pub actuator: ActuatorParams,
    /// Floor friction (every engine) and the reduced engine's contact and limit
    /// solver.
    pub contact: ContactParams,
}

impl Default for WorldParams {
    fn default() -> Self {
        Self {
            articulation: ArticulationKind::default(),
            dt_s: 0.002,
            gravity_mps2: [0.0, 0.0, -crate::constants::EARTH_GRAVITY_MPS2],
            fixed_base: false,
            floor: true,
            solver_iterations: 4,
            stabilization_iterations: 2,
            actuator: ActuatorParams::default(),
            contact: ContactParams::default(),
        }
    }
}

impl WorldParams {
    /// Allowed physics steps: [0.0001, 0.01] s. Beyond 10 ms contact and the PD
    /// loop lose stability for a robot of Magnecko's size; below 0.1 ms a run
    /// costs more than it gains.
    pub const DT_S: ParamRange = ParamRange::closed(1e-4, 0.01, "s");
    /// Allowed rapier solver iterations (substeps) per step: [1, 16].
    pub const SOLVER_ITERATIONS: ParamRange = ParamRange::closed(1.0, 16.0, "");
    /// Allowed rapier stabilization passes per substep: [0, 16].
    pub const STABILIZATION_ITERATIONS: ParamRange = ParamRange::closed(0.0, 16.0, "");
    /// Each component of the gravity vector: any finite value (m/s²).
    pub const GRAVITY_MPS2: ParamRange = ParamRange {
        min: f64::NEG_INFINITY,
        max: f64::INFINITY,
        min_inclusive: false,
        max_inclusive: false,
        unit: "m/s²",
    };

    /// Check every field's range.
    pub fn validate(&self) -> Result<(), WorldError> {
        self.actuator.validate()?;
        Self::DT_S.check("dt_s", self.dt_s)?;
        self.contact.validate()?;
        Self::SOLVER_ITERATIONS.check_count("solver_iterations", self.solver_iterations)?;
        Self::STABILIZATION_ITERATIONS
            .check_count("stabilization_iterations", self.stabilization_iterations)?;
        for g in self.gravity_mps2 {
            Self::GRAVITY_MPS2.check("gravity_mps2", g)?;
        }
        Ok(())
    }
}

/// The engine `params` name, built from `setup`.
fn engine_for(
    params: &WorldParams,
    setup: &EngineSetup<'_>,
) -> Result<Box<dyn Engine>, EngineError> {
    let rapier = |joints| RapierSettings {
        joints,
        solver_iterations: params.solver_iterations,
        stabilization_iterations: params.stabilization_iterations,
        implicit_drives: params.actuator.model == ActuatorModel::Implicit,
    };
    Ok(match params.articulation {
        ArticulationKind::Reduced => Box::new(ReducedArticulation::new(setup)?),
        ArticulationKind::ImpulseJoints => {
            Box::new(RapierEngine::new(setup, rapier(RapierJoints::Impulse))?)
        }
        ArticulationKind::Multibody => {
            Box::new(RapierEngine::new(setup, rapier(RapierJoints::Multibody))?)
        }
    })
}

/// The simulated world with one robot: the engine, the actuators, the joint-state
/// cache and the external forces of the next step.
pub struct RobotWorld {
    /// The engine. Private: only [`Self::step`] moves the robot, so the joint
    /// state cached after each step stays true.
    engine: Box<dyn Engine>,
    model: RobotModel,
    params: WorldParams,
    /// Effort limit of each joint (N m or N; infinite: none), model order.
    effort_nm: Vec<f64>,
    /// Each joint's own actuation values, with the actuator's scalars filled
    /// in where the model gives none, model order.
    joint_actuation: Vec<JointActuation>,
    command: JointCommand,
    /// Per-step drive buffer handed to the engine.
    drives: Vec<JointDrive>,
    torque_nm: Vec<f64>,
    friction_nm: Vec<f64>,
    /// Per-step buffer of the engine's applied implicit torques.
    implicit_nm: Vec<f64>,
    external: Vec<ExternalForce>,
    step_count: u64,
    /// Joint positions and velocities, model order, as of the end of the last step
    /// (or construction): computed once per step, read by every accessor.
    q_rad: Vec<f64>,
    qd_radps: Vec<f64>,
    /// Wall-clock time spent in the engine's step so far, s (timing only).
    physics_wall_s: f64,
}

impl RobotWorld {
    /// Build the world: the model (fixed joints merged) placed at `world_from_base`
    /// with joint positions `q0_rad` (model joint order), at rest, in the engine
    /// `params.articulation` names. The command is initialised to hold `q0_rad`
    /// with no feed-forward.
    pub fn new(
        model: &RobotModel,
        params: WorldParams,
        world_from_base: Isometry3<f64>,
        q0_rad: &[f64],
    ) -> Result<Self, WorldError> {
        params.validate()?;
        let model = model.merged();
        if let Some(l) = model
            .links
            .iter()
            .find(|l| !(l.mass_kg > 0.0 && l.mass_kg.is_finite()))
        {
            return Err(WorldError::Massless(l.name.clone()));
        }
        // the joint count against the model, the same error for every engine
        model.link_poses(q0_rad)?;
        let setup = EngineSetup {
            model: &model,
            world_from_base,
            q0_rad,
            fixed_base: params.fixed_base,
            floor: params.floor,
            contact: params.contact,
            armature_kgm2: params.actuator.armature_kgm2,
        };
        let engine = engine_for(&params, &setup)?;
        let effort_nm: Vec<f64> = model.actuated_joints().map(|j| j.limits.effort).collect();
        let act = params.actuator;
        let joint_actuation: Vec<JointActuation> = model
            .actuated_joints()
            .map(|j| {
                let a = j.actuation;
                JointActuation {
                    armature_kgm2: Some(a.armature_kgm2.unwrap_or(act.armature_kgm2)),
                    coulomb_friction_nm: Some(
                        a.coulomb_friction_nm.unwrap_or(act.coulomb_friction_nm),
                    ),
                    viscous_friction_nms_per_rad: Some(
                        a.viscous_friction_nms_per_rad
                            .unwrap_or(act.viscous_friction_nms_per_rad),
                    ),
                    ..a
                }
            })
            .collect();
        for (j, a) in model.actuated_joints().zip(&joint_actuation) {
            for (name, v) in [
                ("armature_kgm2", a.armature_kgm2),
                ("coulomb_friction_nm", a.coulomb_friction_nm),
                (
                    "viscous_friction_nms_per_rad",
                    a.viscous_friction_nms_per_rad,
                ),
                ("kp_nm_per_rad", a.kp_nm_per_rad),
                ("kd_nms_per_rad", a.kd_nms_per_rad),
            ] {
                if let Some(v) = v
                    && !(v.is_finite() && v >= 0.0)
                {
                    return Err(WorldError::JointActuation {
                        joint: j.name.clone(),
                        name,
                        value: v,
                    });
                }
            }
        }
        let n = effort_nm.len();
        let mut world = Self {
            engine,
            model,
            params,
            effort_nm,
            joint_actuation,
            command: JointCommand::new(q0_rad.to_vec(), vec![0.0; n]),
            drives: vec![JointDrive::default(); n],
            torque_nm: vec![0.0; n],
            friction_nm: vec![0.0; n],
            implicit_nm: vec![0.0; n],
            external: Vec::new(),
            step_count: 0,
            q_rad: vec![0.0; n],
            qd_radps: vec![0.0; n],
            physics_wall_s: 0.0,
        };
        world.refresh_joint_state();
        Ok(world)
    }

    /// Set the base twist (velocity of the base-frame origin, angular velocity,
    /// world) and the joint velocities (model order), e.g. to start a momentum or
    /// energy check; the joint state readout follows. rapier's engines:
    /// [`EngineError::Unsupported`].
    pub fn set_velocity(
        &mut self,
        v_base_mps: Vector3<f64>,
        w_base_radps: Vector3<f64>,
        qd: &[f64],
    ) -> Result<(), WorldError> {
        self.engine.set_velocity(v_base_mps, w_base_radps, qd)?;
        self.refresh_joint_state();
        Ok(())
    }

    /// The simulated (merged) model: link indices of every per-link output refer to it.
    pub fn model(&self) -> &RobotModel {
        &self.model
    }

    /// The parameters.
    pub fn params(&self) -> &WorldParams {
        &self.params
    }

    /// Physics step (s).
    pub fn dt_s(&self) -> f64 {
        self.params.dt_s
    }

    /// Simulated time (s).
    pub fn time_s(&self) -> f64 {
        self.step_count as f64 * self.params.dt_s
    }

    /// Set gravity (world, m/s²), from the next step on.
    pub fn set_gravity(&mut self, gravity_mps2: Vector3<f64>) {
        self.params.gravity_mps2 = gravity_mps2.into();
    }

    /// Gravity (world, m/s²).
    pub fn gravity(&self) -> Vector3<f64> {
        Vector3::from(self.params.gravity_mps2)
    }

    /// Pose of every link (`world_from_link`), merged-model order.
    pub fn world_from_links(&self) -> Vec<Isometry3<f64>> {
        self.engine.world_from_links()
    }

    /// Base pose `world_from_base`.
    pub fn world_from_base(&self) -> Isometry3<f64> {
        self.engine.world_from_link(0)
    }

    /// Base twist in the world frame: (linear velocity of the base-frame origin (m/s),
    /// angular velocity (rad/s)).
    pub fn base_twist(&self) -> (Vector3<f64>, Vector3<f64>) {
        let (w, v) = self.engine.link_twist(0);
        (v, w)
    }

    /// Velocity of a point fixed to link `link`, given in world coordinates (m/s).
    pub fn point_velocity(&self, link: usize, point_world_m: &Vector3<f64>) -> Vector3<f64> {
        self.engine.point_velocity(link, point_world_m)
    }

    /// Inverse effective mass of the world point `point_world_m` fixed to link
    /// `link`, 1/kg (3×3, world axes): the point's velocity change per unit
    /// impulse applied at it in the next step, without contacts (they can only
    /// make it heavier). The reduced engine: `J H⁻¹ Jᵀ` of the whole
    /// articulation, with its implicit joint drives, as factorized in the last
    /// step. rapier's engines: the link alone as a free rigid body,
    /// `I/m − [r]× I⁻¹ [r]×` (r from its centre of mass), an upper bound: the
    /// joints and the other links can only make the point heavier (zero for a
    /// welded base).
    pub fn point_inverse_mass_per_kg(
        &self,
        link: usize,
        point_world_m: &Vector3<f64>,
    ) -> Result<Matrix3<f64>, WorldError> {
        if link >= self.model.links.len() {
            return Err(WorldError::NoLink(link));
        }
        Ok(self.engine.point_inverse_mass_per_kg(link, point_world_m))
    }

    /// Pose of the named model frame (e.g. `rope_attachment`) in the world.
    pub fn world_from_frame(&self, name: &str) -> Option<Isometry3<f64>> {
        let f = self.model.frame(name)?;
        Some(self.engine.world_from_link(f.link) * f.link_from_frame)
    }

    /// Kinetic energy of the links (J): Σ ½ m |v_c|² + ½ ωᵀ I_c ω over the
    /// merged model's links, from the engine's link poses and twists (armature
    /// not included).
    pub fn kinetic_energy_j(&self) -> f64 {
        (0..self.model.links.len())
            .map(|l| {
                let (m, c, ic, w) = self.link_motion(l);
                0.5 * m * c.1.norm_squared() + 0.5 * w.dot(&(ic * w))
            })
            .sum()
    }

    /// Total (angular momentum about the world origin, linear momentum) of the
    /// links (world): Σ (c × m v_c + I_c ω), Σ m v_c.
    pub fn momentum(&self) -> (Vector3<f64>, Vector3<f64>) {
        let mut angular = Vector3::zeros();
        let mut linear = Vector3::zeros();
        for l in 0..self.model.links.len() {
            let (m, (c, v), ic, w) = self.link_motion(l);
            angular += c.cross(&(v * m)) + ic * w;
            linear += v * m;
        }
        (angular, linear)
    }

    /// Link `l`'s mass, (centre of mass, its velocity), inertia about the centre
    /// of mass and angular velocity, all world.
    #[allow(clippy::type_complexity)]
    fn link_motion(
        &self,
        l: usize,
    ) -> (
        f64,
        (Vector3<f64>, Vector3<f64>),
        nalgebra::Matrix3<f64>,
        Vector3<f64>,
    ) {
        let link = &self.model.links[l];
        let pose = self.engine.world_from_link(l);
        let (w, v_origin) = self.engine.link_twist(l);
        let rot = pose.rotation.to_rotation_matrix();
        let c = pose * nalgebra::Point3::from(link.com_in_link_m);
        let v_c = v_origin + w.cross(&(c.coords - pose.translation.vector));
        let ic = rot.matrix() * link.inertia_kgm2 * rot.matrix().transpose();
        (link.mass_kg, (c.coords, v_c), ic, w)
    }

    /// Recompute the cached joint state from the engine (after anything moves the
    /// robot).
    fn refresh_joint_state(&mut self) {
        self.engine
            .read_joint_state(&mut self.q_rad, &mut self.qd_radps);
    }

    /// Joint positions (rad or m), model joint order.
    pub fn joint_positions(&self) -> Vec<f64> {
        self.q_rad.clone()
    }

    /// Joint velocities (rad/s or m/s), model joint order.
    pub fn joint_velocities(&self) -> Vec<f64> {
        self.qd_radps.clone()
    }

    /// Joint positions (rad or m), model joint order, borrowed (no allocation).
    pub fn joint_positions_rad(&self) -> &[f64] {
        &self.q_rad
    }

    /// Joint velocities (rad/s or m/s), model joint order, borrowed (no allocation).
    pub fn joint_velocities_radps(&self) -> &[f64] {
        &self.qd_radps
    }

    /// Set the joint command (targets, feed-forward, optional per-joint gains), held
    /// until changed.
    pub fn set_command(&mut self, command: JointCommand) -> Result<(), WorldError> {
        command.validate(self.effort_nm.len())?;
        self.command = command;
        Ok(())
    }

    /// The current joint command.
    pub fn command(&self) -> &JointCommand {
        &self.command
    }

    /// Apply `force_world_n` at `point_world_m` on link `link` during the next step only
    /// (call before every step, e.g. with the rope force).
    pub fn apply_external_force(
        &mut self,
        link: usize,
        point_world_m: Vector3<f64>,
        force_world_n: Vector3<f64>,
    ) -> Result<(), WorldError> {
        if link >= self.model.links.len() {
            return Err(WorldError::NoLink(link));
        }
        self.external.push((link, point_world_m, force_world_n));
        Ok(())
    }

    /// Actuator torque each joint received in the last step (N m or N), model order:
    /// explicit: exactly the applied torque; implicit: the engine's applied implicit
    /// torque where it reports one (reduced: exactly; impulse joints: −λ·n/dt from
    /// the last substep's motor impulse), else (multibody) the PD law evaluated on
    /// the end-of-step state the motor solved for (see docs/robot-models.md).
    /// Joint friction is not included (see [`Self::joint_friction_torques`]).
    pub fn joint_torques(&self) -> &[f64] {
        &self.torque_nm
    }

    /// Wall-clock time spent inside the engine's step since the world was built, s
    /// (machine-dependent; for profiling, e.g. `offload-twin bench`).
    pub fn physics_wall_s(&self) -> f64 {
        self.physics_wall_s
    }

    /// Joint friction torque applied in the last step (N m or N), model order.
    pub fn joint_friction_torques(&self) -> &[f64] {
        &self.friction_nm
    }

    /// Contact state of each foot (leaf link) with the floor in the last step.
    pub fn foot_contacts(&self) -> Vec<FootContact> {
        self.engine.foot_contacts(self.params.dt_s)
    }

    /// Advance one step of `dt_s`: the actuator and friction laws on the cached
    /// joint state become one drive per joint; the engine steps with them, gravity
    /// and the external forces; the joint state is read back once.
    pub fn step(&mut self) -> Result<(), WorldError> {
        for k in 0..self.drives.len() {
            self.drives[k] = self.drive(k);
        }
        let gravity = self.gravity();
        let start = std::time::Instant::now();
        self.engine
            .step(self.params.dt_s, &gravity, &self.drives, &self.external)?;
        self.physics_wall_s += start.elapsed().as_secs_f64();
        self.external.clear();
        self.step_count += 1;
        self.refresh_joint_state();
        if self.params.actuator.model == ActuatorModel::Implicit {
            self.implicit_torques();
        }
        if let Some(l) = self.engine.non_finite_link() {
            return Err(WorldError::Unstable {
                step: self.step_count,
                time_s: self.time_s(),
                link: self.model.links[l].name.clone(),
            });
        }
        Ok(())
    }

    /// Joint `k`'s drive for the next step from the actuator law on the cached
    /// state (forces do not move the robot before the step): explicit, the PD
    /// torque (stored for [`Self::joint_torques`]) plus friction as a force;
    /// implicit, as rapier's motor, the feed-forward folded into the spring's
    /// target and friction as a force. The friction is stored for
    /// [`Self::joint_friction_torques`].
    fn drive(&mut self, k: usize) -> JointDrive {
        let act = self.params.actuator;
        let q = self.q_rad[k];
        let qd = self.qd_radps[k];
        let (kp, kd) = self.gains(k);
        let qt = self.command.q_target_rad[k];
        let ff = self.command.tau_ff_nm[k];
        let effort = self.effort_nm[k];
        let joint = &self.joint_actuation[k];
        let friction = friction_torque_nm(
            qd,
            joint.coulomb_friction_nm.unwrap_or(0.0),
            joint.viscous_friction_nms_per_rad.unwrap_or(0.0),
            act.coulomb_smoothing_radps,
        );
        self.friction_nm[k] = friction;
        match act.model {
            ActuatorModel::Explicit => {
                let tau = pd_torque_nm(kp, kd, qt, q, qd, ff, effort);
                self.torque_nm[k] = tau;
                JointDrive {
                    explicit_nm: friction + tau,
                    ..JointDrive::default()
                }
            }
            ActuatorModel::Implicit => {
                let (target, rest_ff) = implicit_target_and_force(kp, qt, ff);
                JointDrive {
                    explicit_nm: friction + rest_ff,
                    kp,
                    kd,
                    target,
                    effort: if effort.is_finite() {
                        effort
                    } else {
                        f64::INFINITY
                    },
                }
            }
        }
    }

    /// Joint `k`'s PD gains: the command's per-joint gains, else the joint's
    /// own (`Joint::actuation`, e.g. a scenario's actuator group), else the
    /// actuator's scalars.
    fn gains(&self, k: usize) -> (f64, f64) {
        let joint = &self.joint_actuation[k];
        let act = ActuatorParams {
            kp_nm_per_rad: joint
                .kp_nm_per_rad
                .unwrap_or(self.params.actuator.kp_nm_per_rad),
            kd_nms_per_rad: joint
                .kd_nms_per_rad
                .unwrap_or(self.params.actuator.kd_nms_per_rad),
            ..self.params.actuator
        };
        self.command.gains(k, &act)
    }

    /// After an implicit step: each joint's torque, the implicit part as the
    /// engine applied it (or, where it does not report it, the PD law on the
    /// end-of-step state it solved for) plus the feed-forward left as a force.
    fn implicit_torques(&mut self) {
        let reported = self
            .engine
            .applied_implicit_torques(self.params.dt_s, &mut self.implicit_nm);
        for k in 0..self.torque_nm.len() {
            let (kp, kd) = self.gains(k);
            let ff = self.command.tau_ff_nm[k];
            self.torque_nm[k] = if reported {
                let (_, rest_ff) = implicit_target_and_force(kp, 0.0, ff);
                self.implicit_nm[k] + rest_ff
            } else {
                let (q, qd) = (self.q_rad[k], self.qd_radps[k]);
                let effort = self.effort_nm[k];
                if kp > 0.0 {
                    pd_torque_nm(kp, kd, self.command.q_target_rad[k], q, qd, ff, effort)
                } else {
                    pd_torque_nm(0.0, kd, 0.0, 0.0, qd, 0.0, effort) + ff
                }
            };
        }
    }
}
