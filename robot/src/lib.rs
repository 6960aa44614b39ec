//! Legged robot models for the offload twin: URDF loading, the built-in
//! Magnecko-like robot, the rapier articulation, actuators and the power model.

pub mod control;
