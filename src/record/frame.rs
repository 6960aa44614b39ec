//! Engine-independent data the simulation hands to the recorder.
//!
//! Everything is plain data in SI units, world frame (z up), with nalgebra types
//! at the boundary, so the coupled simulation can fill it from the robot's engine
//! and the rig models without the recorder knowing either.

use std::path::PathBuf;

use nalgebra::{Isometry3, Point3, Vector3};

/// One visual primitive of a link, in the link's frame.
///
/// Axes follow URDF: cylinders and capsules lie along the shape's local z axis,
/// centred on the shape origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LinkShape {
    /// A box with the given half extents along the shape's x, y, z, m.
    Box {
        /// Half of the edge lengths, m.
        half_extents_m: Vector3<f64>,
    },
    /// A solid cylinder along the shape's z axis, centred.
    Cylinder {
        /// Radius, m.
        radius_m: f64,
        /// Full length along z, m.
        length_m: f64,
    },
    /// A sphere centred on the shape origin.
    Sphere {
        /// Radius, m.
        radius_m: f64,
    },
    /// A capsule along the shape's z axis, centred.
    Capsule {
        /// Radius of the cylinder and of the end caps, m.
        radius_m: f64,
        /// Distance between the centres of the two end caps, m.
        length_m: f64,
    },
}

/// One shape placed on a link.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeVisual {
    /// The primitive.
    pub shape: LinkShape,
    /// Where the shape sits on the link: `p_in_link = link_from_shape * p_in_shape`.
    pub link_from_shape: Isometry3<f64>,
    /// Colour as sRGB red, green, blue, alpha (alpha 255 is opaque).
    pub color_rgba: [u8; 4],
}

/// A mesh file placed on a link, drawn by rerun's `Asset3D`.
///
/// rerun reads STL, OBJ, glTF and GLB; other formats (e.g. COLLADA `.dae`)
/// are rejected by [`super::Recorder::log_robot_geometry`]
/// ([`super::RecordError::MeshFormat`]), so the caller draws something else
/// for them.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshVisual {
    /// The mesh file; read once, when the geometry is logged.
    pub path: PathBuf,
    /// Where the mesh sits on the link: `p_in_link = link_from_mesh * (scale ∘ p_in_mesh)`.
    pub link_from_mesh: Isometry3<f64>,
    /// Scale along the mesh's x, y, z (URDF `scale`; 1 for metres).
    pub scale: [f64; 3],
    /// Tint as sRGB red, green, blue, alpha (multiplies the mesh's own colours).
    pub color_rgba: [u8; 4],
}

/// File extensions rerun's `Asset3D` can draw (lower case).
pub const MESH_EXTENSIONS: [&str; 4] = ["stl", "obj", "gltf", "glb"];

/// The visual of one link: its name (the entity name), its shapes and meshes.
///
/// The link's index in the slice given to [`super::Recorder::log_robot_geometry`]
/// is the index that [`StepFrame::link_poses`] refers to.
#[derive(Debug, Clone, PartialEq)]
pub struct LinkVisual {
    /// Link name, e.g. `"base"` or `"lf_knee"`; becomes `<prefix>/robot/<name>`.
    /// Any characters are allowed (rerun escapes them); names must be unique.
    pub name: String,
    /// The shapes drawn for this link (may be empty: then only the frame moves).
    pub shapes: Vec<ShapeVisual>,
    /// The meshes drawn for this link, each at `<prefix>/robot/<name>/mesh_<k>`.
    pub meshes: Vec<MeshVisual>,
}

/// The gantry's outline, drawn as a wireframe box standing on the floor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GantryVisual {
    /// Half of the gantry footprint along world x and y, m.
    pub half_footprint_m: [f64; 2],
    /// Height of the gantry's top above the floor, m (the guide sits near the top).
    pub height_m: f64,
}

/// The rope and spring state at one control step, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeFrame {
    /// Where the rope leaves the PTFE guide, world frame, m.
    pub guide_exit_world_m: Point3<f64>,
    /// Where the rope is tied to the robot, world frame, m.
    pub attachment_world_m: Point3<f64>,
    /// Rope tension at the robot, N (≥ 0; 0 when slack).
    pub tension_n: f64,
    /// Rope force on the robot minus the required offload force (the lift
    /// that makes the robot feel the target gravity, straight up), world frame,
    /// N. Its horizontal part is the paper's F_ε,r; minus its vertical part is
    /// the offload error (required offload − the rope's vertical force), which
    /// holds the spring's force error, friction and the rope's dynamics as well
    /// as the tilt (the paper's geometric F_ε,z alone is tension − vertical
    /// force, see [`super::series`]).
    pub error_force_world_n: Vector3<f64>,
    /// Extension of the constant-force springs from their rest stop, m.
    pub spring_extension_m: f64,
}

/// Everything logged at one control step.
///
/// Reuse one `StepFrame` across steps (call [`StepFrame::clear`] and refill it) so
/// that the simulation does not allocate per step; the recorder only reads it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepFrame {
    /// `(link index, world_from_link)` for each link to move this step.
    pub link_poses: Vec<(usize, Isometry3<f64>)>,
    /// The rope, when the run has a rig (`None` in ideal mode).
    pub rope: Option<RopeFrame>,
    /// Gantry position on the floor, world x and y, m (`None` without a gantry).
    pub gantry_position_m: Option<[f64; 2]>,
    /// Where the feet touch the floor this step, world frame, m (feet not in
    /// contact are left out); drawn as markers at `<prefix>/robot/contacts`.
    pub contact_points_world_m: Vec<Point3<f64>>,
    /// Named time series, e.g. `("power/total_w", 23.4)`, logged at this
    /// step's time (series sampled faster than the steps go through
    /// [`super::Recorder::log_scalars`] instead).
    ///
    /// The part before the first `/` is the plot the series is drawn in (see
    /// [`super::series`]); the name becomes the entity `<prefix>/plots/<name>`.
    /// Use the same names, ideally in the same order, every step.
    pub scalars: Vec<(&'static str, f64)>,
}

impl StepFrame {
    /// Empties the frame, keeping its allocations.
    pub fn clear(&mut self) {
        self.link_poses.clear();
        self.rope = None;
        self.gantry_position_m = None;
        self.contact_points_world_m.clear();
        self.scalars.clear();
    }
}

/// Severity of an event message (see [`super::Recorder::log_event`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventLevel {
    /// Something worth knowing (a command change, the start of a phase).
    Info,
    /// Something suspicious (rope slack, the gantry lagging far behind).
    Warn,
    /// Something that stopped the run (NaN, an exploding velocity, an end stop hit).
    Error,
}
