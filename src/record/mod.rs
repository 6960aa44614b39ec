//! Recording a run to a rerun `.rrd` file, for people to watch.
//!
//! The coupled simulation fills a [`StepFrame`] every control step and hands it
//! to [`Recorder::log_step`]; the recorder buffers the numbers in columns and
//! sends them to rerun in batches, so recording costs little per step.
//!
//! # Entity layout (under a per-run prefix such as `rig` or `ideal`)
//!
//! | entity | what | logged |
//! | --- | --- | --- |
//! | `<prefix>` | `ViewCoordinates` right-handed, z up | static |
//! | `<prefix>/robot/<link>` | link shapes (boxes, cylinders, spheres, capsules) + `Transform3D` world_from_link | shapes static, transform per step |
//! | `<prefix>/rope` | `LineStrips3D` guide exit → attachment | per step |
//! | `<prefix>/springs` | `LineStrips3D` bar of length = spring extension, hanging beside the guide | per step |
//! | `<prefix>/gantry` | wireframe `Boxes3D` + `Transform3D` translation (x, y, 0) | box static, transform per step |
//! | `<prefix>/forces/tension` | `Arrows3D` at the attachment, along the rope, [`RecorderParams::tension_arrow_n_per_m`] | per step |
//! | `<prefix>/forces/error` | `Arrows3D` at the attachment, the error force, [`RecorderParams::error_arrow_n_per_m`] | per step |
//! | `<prefix>/plots/<group>/<name>` | `Scalars` + static `SeriesLines` name | per step |
//! | `<prefix>/events` | `TextLog` | when logged |
//!
//! Time is on one timeline, [`SIM_TIMELINE`] (`sim_time`, a duration in
//! seconds of simulated time). The file opens with the layout of
//! [`blueprint_for`]. See `docs/recording.md`.

mod blueprint;
mod error;
mod frame;
mod params;
mod recorder;
pub mod series;

pub use blueprint::blueprint_for;
pub use error::RecordError;
pub use frame::{
    EventLevel, GantryVisual, LinkShape, LinkVisual, RopeFrame, ShapeVisual, StepFrame,
};
pub use params::RecorderParams;
pub use recorder::{Recorder, open_stream};

/// The timeline of simulated time, a duration in seconds.
pub const SIM_TIMELINE: &str = "sim_time";
