//! Errors of the recording module.

use std::path::PathBuf;

/// What can go wrong while writing a recording.
///
/// Messages name the offending value and, for parameters, the allowed range.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The `.rrd` file could not be created (directory missing, no permission, …).
    #[error("cannot create the recording file {path}: {source}")]
    Create {
        /// The file that was to be written.
        path: PathBuf,
        /// What rerun reported.
        #[source]
        source: rerun::RecordingStreamError,
    },

    /// The thread sending the blueprint panicked.
    #[error("the thread sending the recording's blueprint panicked")]
    BlueprintThread,

    /// rerun refused to serialise or send data.
    #[error("rerun could not log the recording data: {0}")]
    Rerun(#[from] rerun::RecordingStreamError),

    /// rerun could not serialise component data.
    #[error("rerun could not serialise the recording data: {0}")]
    Serialization(#[from] rerun::SerializationError),

    /// The file sink could not be flushed to disk.
    #[error("the recording could not be flushed to disk: {0}")]
    Flush(#[from] rerun::sink::SinkFlushError),

    /// An entity-path prefix or series name that rerun cannot use as written.
    #[error(
        "{what} {value:?} is not allowed: use 1 to 64 characters from [A-Za-z0-9_-], \
         with single '/' between parts and none at the ends"
    )]
    InvalidName {
        /// Which name (`"prefix"`, `"series name"`).
        what: &'static str,
        /// The rejected name.
        value: String,
    },

    /// rerun needs an application id to group recordings.
    #[error("the recording's application id is empty; give a name such as \"offload_twin\"")]
    EmptyApplicationId,

    /// A step referred to a link that [`crate::record::Recorder::log_robot_geometry`] never declared.
    #[error(
        "link index {index} is unknown: the robot geometry declared {known} links (0..{known})"
    )]
    UnknownLink {
        /// The index in the step frame.
        index: usize,
        /// How many links the geometry declared.
        known: usize,
    },

    /// Two links with the same name would share one entity.
    #[error("link name {name:?} is used twice in the robot geometry; link names must be unique")]
    DuplicateLinkName {
        /// The repeated name.
        name: String,
    },

    /// The robot geometry was logged twice, or after the first step.
    #[error("the robot geometry must be logged once, before the first step")]
    GeometryAlreadyLogged,

    /// A recorder parameter is outside its range.
    #[error("recorder parameter `{name}` = {value} is out of range: allowed {allowed}")]
    InvalidParam {
        /// The parameter's field name in [`crate::record::RecorderParams`].
        name: &'static str,
        /// The rejected value, printed.
        value: String,
        /// The allowed range, in words.
        allowed: &'static str,
    },

    /// A time stamp that is not a finite number of seconds.
    #[error("simulation time t_s = {t_s} is not finite")]
    NonFiniteTime {
        /// The rejected time, in seconds.
        t_s: f64,
    },

    /// The blueprint could not be built.
    #[error("the recording's blueprint could not be built: {0}")]
    Blueprint(String),

    /// A link mesh is in a format rerun cannot draw.
    #[error(
        "link `{link}`: mesh {path} has a format rerun cannot draw (allowed: .stl, .obj, .gltf, .glb)"
    )]
    MeshFormat {
        /// Link name.
        link: String,
        /// The mesh file.
        path: std::path::PathBuf,
    },

    /// A link mesh could not be read.
    #[error("link `{link}`: cannot read mesh {path}: {source}")]
    MeshRead {
        /// Link name.
        link: String,
        /// The mesh file.
        path: std::path::PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}
