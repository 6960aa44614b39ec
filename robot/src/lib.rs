//! Legged robot models for the offload twin: URDF loading, the built-in
//! Magnecko-like robot, the engines that step a robot (offload-twin's reduced
//! engine and rapier's two articulations, behind one interface), actuators, leg
//! gravity compensation and the seed paper's power model.
//!
//! Typical use: get a [`model::RobotModel`] from [`magnecko::model`] or
//! [`urdf::load_urdf_file`], build an [`articulation::RobotWorld`], set a
//! [`actuator::JointCommand`] (targets + [`gravity_comp::leg_gravity_torques`]),
//! apply external forces (the rope), `step()`, read joint state, base pose,
//! [`articulation::RobotWorld::joint_torques`] and foot contacts, and feed them to
//! a [`power::PowerMeter`].

pub mod actuator;
pub mod articulation;
pub mod constants;
pub mod contact;
pub mod control;
pub mod engine;
pub mod gravity_comp;
pub mod magnecko;
pub mod model;
pub mod power;
pub mod randomize;
pub mod range;
pub mod statics;
pub mod urdf;
pub mod urdf_export;

pub use articulation::{ArticulationKind, FootContact, RobotWorld, WorldError, WorldParams};
pub use constants::EARTH_GRAVITY_MPS2;
pub use contact::ContactParams;
pub use model::RobotModel;
pub use range::{ParamRange, RangeError};
