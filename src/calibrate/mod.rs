//! Offload calibration: plan how to make the rig emulate a target gravity
//! ([`plan`]) and identify the rig's spring and guide from scale readings
//! ([`identify`]). Both solve convex problems with clarabel through [`qp`].
//!
//! See `docs/calibration.md` for the physics and where the paper's arithmetic
//! holds.

pub mod identify;
pub mod plan;
pub mod qp;

pub use plan::{
    BallastMount, BaseRect, CalibrationProblem, CalibrationReport, MassBudget, Plan, PlanError,
    PlanWeights, RemovablePart, SimModel, SpringSupply,
};
