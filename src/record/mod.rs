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
//! | `<prefix>/robot/<link>/mesh_<k>` | `Asset3D` (STL, OBJ, glTF, GLB) + static `Transform3D` link_from_mesh with scale | static |
//! | `<prefix>/contacts` | `Points3D` where the feet touch the floor | per step |
//! | `<prefix>/rope` | `LineStrips3D` guide exit → attachment | per step |
//! | `<prefix>/springs` | `LineStrips3D` bar of length = spring extension, hanging beside the guide | per step |
//! | `<prefix>/gantry` | wireframe `Boxes3D` + `Transform3D` translation (x, y, 0) | box static, transform per step |
//! | `<prefix>/forces/tension` | `Arrows3D` at the attachment, along the rope, [`RecorderParams::tension_arrow_n_per_m`] | per step |
//! | `<prefix>/forces/radial_error` | `Arrows3D` at the attachment, horizontal F_ε,r, [`RecorderParams::radial_error_arrow_n_per_m`] | per step |
//! | `<prefix>/forces/offload_error` | `Arrows3D` vertical, F_v − F_req, ending (shortfall) or starting (surplus) at the attachment, [`RecorderParams::offload_error_arrow_n_per_m`] | per step |
//! | `<prefix>/plots/<group>/<name>` | `Scalars` + static `SeriesLines` name | per step or per sample ([`Recorder::log_scalars`]) |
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

pub use blueprint::{Camera, Layout, blueprint_for, send_blueprint};
pub use error::RecordError;
pub use frame::{
    EventLevel, GantryVisual, LinkShape, LinkVisual, MESH_EXTENSIONS, MeshVisual, RopeFrame,
    ShapeVisual, StepFrame,
};
pub use params::RecorderParams;
pub use recorder::{CAMERA_TARGET, CAMERA_TARGET_HEIGHT_SHARE, Recorder, colors, open_stream};

/// The timeline of simulated time, a duration in seconds.
pub const SIM_TIMELINE: &str = "sim_time";
