//! Physical component models of a passive gravity-offload rig.
//!
//! One module per physical component. Each has a parameter struct (serde,
//! documented defaults in SI units, validated on construction), a separate
//! state struct where it has dynamics, and force laws as pure functions that do
//! not depend on any physics engine.
