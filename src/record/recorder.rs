//! [`Recorder`]: buffers each control step in columns and hands them to a rerun
//! [`RecordingStream`] that saves to an `.rrd` file.
//!
//! Per step the recorder only copies numbers into pre-grown column buffers (no
//! rerun call, no allocation once the buffers have grown); every
//! [`RecorderParams::flush_every_steps`] steps it sends one columnar chunk per
//! entity with `send_columns`. This keeps the per-step cost to a few hundred
//! nanoseconds, far below the rerun row API's cost of one message per entity.

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rerun::components::FillMode;
use rerun::{
    Arrows3D, Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, EntityPath, EntityPathPart,
    LineStrips3D, Quaternion, RecordingStream, RecordingStreamBuilder, Scalars, SeriesLines,
    TextLog, TimeColumn, Transform3D, ViewCoordinates,
};

use super::blueprint::blueprint_for;
use super::frame::{EventLevel, GantryVisual, LinkShape, LinkVisual, RopeFrame, StepFrame};
use super::{RecordError, RecorderParams, SIM_TIMELINE, series};

/// Line radius of the rope, m.
const ROPE_RADIUS_M: f32 = 0.004;
/// Line radius of the spring-extension bar, m.
const SPRING_BAR_RADIUS_M: f32 = 0.02;
/// Shaft radius of the force arrows, m.
const ARROW_RADIUS_M: f32 = 0.008;

/// Opens an `.rrd` file for writing and sends the blueprint for the runs that
/// will be logged into it under `prefixes`.
///
/// Use it with [`Recorder::with_stream`] to put several runs in one file; the file
/// is complete once the last clone of the returned stream is dropped (or after
/// [`RecordingStream::finalize_deferred_sinks`]). Recording is enabled even when
/// the `RERUN` environment variable says otherwise: a run asked for a file.
pub fn open_stream(
    path: &Path,
    application_id: &str,
    prefixes: &[&str],
) -> Result<RecordingStream, RecordError> {
    open_stream_with(path, application_id, prefixes, true)
}

/// [`open_stream`], with the blueprint sent at once (`blueprint`) or not at all
/// (the caller sends it, see [`Recorder::create`]).
fn open_stream_with(
    path: &Path,
    application_id: &str,
    prefixes: &[&str],
    blueprint: bool,
) -> Result<RecordingStream, RecordError> {
    for prefix in prefixes {
        validate_name("prefix", prefix)?;
    }
    let application_id = rerun::ApplicationId::try_new(application_id)
        .map_err(|_| RecordError::EmptyApplicationId)?;
    let builder = RecordingStreamBuilder::new(application_id).enabled(true);
    let builder = if blueprint {
        builder.with_blueprint(blueprint_for(prefixes))
    } else {
        builder
    };
    builder.save(path).map_err(|source| RecordError::Create {
        path: path.to_path_buf(),
        source,
    })
}

/// Records one run under an entity-path prefix. See the module docs of
/// [`crate::record`] for the entity layout.
pub struct Recorder {
    stream: RecordingStream,
    /// Whether [`Recorder::finish`] finalises the file (true for [`Recorder::create`]).
    owns_stream: bool,
    /// The thread sending the blueprint ([`Recorder::create`]), joined before the
    /// file is finalised.
    blueprint_sender: Option<std::thread::JoinHandle<Result<(), rerun::RecordingStreamError>>>,
    prefix: EntityPath,
    prefix_name: String,
    params: RecorderParams,
    geometry_logged: bool,
    steps_buffered: usize,
    links: Vec<PoseTrack>,
    gantry: PoseTrack,
    rope: RopeTrack,
    scalars: Vec<ScalarTrack>,
    scalar_index: HashMap<&'static str, usize>,
}

impl Recorder {
    /// Creates `path` (an `.rrd` file) with a blueprint for this one run and
    /// returns a recorder logging under `prefix` (e.g. `"rig"`).
    ///
    /// The blueprint is serialised on its own thread (rerun builds it through an
    /// in-memory recording of its own, ≈ 6 ms, a third of a short run's whole
    /// recording cost), so that it overlaps the simulation; [`Recorder::finish`]
    /// waits for it before completing the file. The viewer applies a blueprint
    /// wherever it sits in the file.
    pub fn create(path: &Path, application_id: &str, prefix: &str) -> Result<Self, RecordError> {
        let stream = open_stream_with(path, application_id, &[prefix], false)?;
        let mut recorder = Self::with_stream(stream.clone(), prefix)?;
        recorder.owns_stream = true;
        let blueprint = blueprint_for(&[prefix]);
        recorder.blueprint_sender = Some(std::thread::spawn(move || {
            blueprint.send(
                &stream,
                rerun::blueprint::BlueprintActivation {
                    make_active: true,
                    make_default: true,
                },
            )
        }));
        Ok(recorder)
    }

    /// A recorder logging under `prefix` into an existing stream, e.g. one from
    /// [`open_stream`] shared by two runs (`"rig"` and `"ideal"`).
    pub fn with_stream(stream: RecordingStream, prefix: &str) -> Result<Self, RecordError> {
        validate_name("prefix", prefix)?;
        let prefix_path = EntityPath::from(prefix);
        let join = |tail: &str| prefix_path.join(&EntityPath::from(tail));
        let recorder = Self {
            owns_stream: false,
            blueprint_sender: None,
            prefix_name: prefix.to_owned(),
            params: RecorderParams::default(),
            geometry_logged: false,
            steps_buffered: 0,
            links: Vec::new(),
            gantry: PoseTrack::new(join("gantry")),
            rope: RopeTrack::new(&join),
            scalars: Vec::new(),
            scalar_index: HashMap::new(),
            prefix: prefix_path,
            stream,
        };
        recorder.log_static_styles()?;
        Ok(recorder)
    }

    /// Replaces the drawing and batching settings (validated).
    pub fn with_params(mut self, params: RecorderParams) -> Result<Self, RecordError> {
        params.validate()?;
        self.params = params;
        Ok(self)
    }

    /// The settings in use.
    pub fn params(&self) -> &RecorderParams {
        &self.params
    }

    /// The entity-path prefix of this run.
    pub fn prefix(&self) -> &str {
        &self.prefix_name
    }

    /// Logs the robot's shapes, once, before the first step. Link `i` of `links`
    /// becomes `<prefix>/robot/<links[i].name>` and is moved by the
    /// `(i, world_from_link)` entries of [`StepFrame::link_poses`].
    pub fn log_robot_geometry(&mut self, links: &[LinkVisual]) -> Result<(), RecordError> {
        if self.geometry_logged || self.steps_buffered > 0 {
            return Err(RecordError::GeometryAlreadyLogged);
        }
        let mut seen = std::collections::HashSet::new();
        for link in links {
            if !seen.insert(link.name.as_str()) {
                return Err(RecordError::DuplicateLinkName {
                    name: link.name.clone(),
                });
            }
        }
        let robot = self.prefix.join(&EntityPath::from("robot"));
        for link in links {
            let entity = robot.join(&EntityPath::new(vec![EntityPathPart::new(
                link.name.as_str(),
            )]));
            log_link_shapes(&self.stream, &entity, link)?;
            self.links.push(PoseTrack::new(entity));
        }
        self.geometry_logged = true;
        Ok(())
    }

    /// Logs the gantry outline (static); its position comes with each step.
    pub fn log_gantry_geometry(&self, gantry: &GantryVisual) -> Result<(), RecordError> {
        let [hx, hy] = gantry.half_footprint_m;
        let half_z = 0.5 * gantry.height_m;
        self.stream.log_static(
            self.gantry.entity.clone(),
            &Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, half_z]], [[hx, hy, half_z]])
                .with_fill_mode(FillMode::MajorWireframe)
                .with_colors([Color::from_rgb(150, 150, 150)])
                .with_radii([0.01]),
        )?;
        Ok(())
    }

    /// Buffers one control step at simulation time `t_s` (seconds on the
    /// `sim_time` timeline). Every `flush_every_steps` steps the buffers are sent.
    pub fn log_step(&mut self, t_s: f64, frame: &StepFrame) -> Result<(), RecordError> {
        if !t_s.is_finite() {
            return Err(RecordError::NonFiniteTime { t_s });
        }
        let known = self.links.len();
        if let Some(&(index, _)) = frame.link_poses.iter().find(|(index, _)| *index >= known) {
            return Err(RecordError::UnknownLink { index, known });
        }
        for (index, world_from_link) in &frame.link_poses {
            self.links[*index].push(t_s, world_from_link);
        }
        if let Some([x_m, y_m]) = frame.gantry_position_m {
            self.gantry
                .push_translation(t_s, [x_m as f32, y_m as f32, 0.0]);
        }
        if let Some(rope) = &frame.rope {
            self.rope.push(t_s, rope, &self.params);
            for (name, value) in rope_series(rope) {
                self.push_scalar(usize::MAX, name, t_s, value)?;
            }
        }
        for (slot, &(name, value)) in frame.scalars.iter().enumerate() {
            self.push_scalar(slot, name, t_s, value)?;
        }
        self.steps_buffered += 1;
        if self.steps_buffered >= self.params.flush_every_steps {
            self.flush()?;
        }
        Ok(())
    }

    /// Logs a message to `<prefix>/events` at `t_s`, e.g. why a run stopped.
    /// Sent at once, so it survives even if the run ends abruptly afterwards.
    pub fn log_event(
        &mut self,
        t_s: f64,
        level: EventLevel,
        text: &str,
    ) -> Result<(), RecordError> {
        if !t_s.is_finite() {
            return Err(RecordError::NonFiniteTime { t_s });
        }
        let level = match level {
            EventLevel::Info => rerun::components::TextLogLevel::INFO,
            EventLevel::Warn => rerun::components::TextLogLevel::WARN,
            EventLevel::Error => rerun::components::TextLogLevel::ERROR,
        };
        self.stream.send_columns(
            self.prefix.join(&EntityPath::from("events")),
            [TimeColumn::new_duration_secs(SIM_TIMELINE, [t_s])],
            TextLog::new(text)
                .with_level(level)
                .columns_of_unit_batches()?,
        )?;
        Ok(())
    }

    /// Sends everything buffered so far to the stream (the file sink writes it
    /// in the background).
    pub fn flush(&mut self) -> Result<(), RecordError> {
        for link in &mut self.links {
            link.send(&self.stream)?;
        }
        self.gantry.send(&self.stream)?;
        self.rope.send(&self.stream)?;
        for track in &mut self.scalars {
            track.send(&self.stream)?;
        }
        self.steps_buffered = 0;
        Ok(())
    }

    /// Sends what is buffered, waits until the file sink has written it, and, for
    /// a recorder from [`Recorder::create`], completes the file.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.flush()?;
        if let Some(sender) = self.blueprint_sender.take() {
            sender.join().map_err(|_| RecordError::BlueprintThread)??;
        }
        self.stream.flush_blocking()?;
        if self.owns_stream {
            self.stream.finalize_deferred_sinks();
        }
        Ok(())
    }

    fn push_scalar(
        &mut self,
        slot: usize,
        name: &'static str,
        t_s: f64,
        value: f64,
    ) -> Result<(), RecordError> {
        // Fast path: the same series sits in the same slot as last step.
        let index = match self.scalars.get(slot) {
            Some(track) if track.name == name => slot,
            _ => match self.scalar_index.get(name) {
                Some(&index) => index,
                None => self.add_scalar_track(name)?,
            },
        };
        let track = &mut self.scalars[index];
        track.times.push(t_s);
        track.values.push(value);
        Ok(())
    }

    fn add_scalar_track(&mut self, name: &'static str) -> Result<usize, RecordError> {
        validate_name("series name", name)?;
        let entity = self
            .prefix
            .join(&EntityPath::from("plots"))
            .join(&EntityPath::from(name));
        self.stream.log_static(
            entity.clone(),
            &SeriesLines::new().with_names([format!("{}: {name}", self.prefix_name)]),
        )?;
        self.scalars.push(ScalarTrack {
            name,
            entity,
            times: Vec::with_capacity(self.params.flush_every_steps),
            values: Vec::with_capacity(self.params.flush_every_steps),
        });
        let index = self.scalars.len() - 1;
        self.scalar_index.insert(name, index);
        Ok(index)
    }

    fn log_static_styles(&self) -> Result<(), RecordError> {
        self.stream
            .log_static(self.prefix.clone(), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        self.stream.log_static(
            self.rope.rope.clone(),
            &LineStrips3D::update_fields()
                .with_radii([ROPE_RADIUS_M])
                .with_colors([Color::from_rgb(240, 200, 40)]),
        )?;
        self.stream.log_static(
            self.rope.springs.clone(),
            &LineStrips3D::update_fields()
                .with_radii([SPRING_BAR_RADIUS_M])
                .with_colors([Color::from_rgb(60, 200, 90)]),
        )?;
        self.stream.log_static(
            self.rope.tension.clone(),
            &Arrows3D::update_fields()
                .with_radii([ARROW_RADIUS_M])
                .with_colors([Color::from_rgb(40, 120, 240)]),
        )?;
        self.stream.log_static(
            self.rope.error.clone(),
            &Arrows3D::update_fields()
                .with_radii([ARROW_RADIUS_M])
                .with_colors([Color::from_rgb(230, 50, 50)]),
        )?;
        Ok(())
    }
}

impl Drop for Recorder {
    /// Sends whatever is still buffered, so that a run that stops early (an
    /// error, a panic unwinding) keeps its last steps, and waits for the blueprint
    /// thread. Errors cannot be reported here; call [`Recorder::finish`] to see
    /// them.
    fn drop(&mut self) {
        if self.steps_buffered > 0 {
            let _ = self.flush();
        }
        // the blueprint thread holds a clone of the stream: wait for it, so that
        // the file is complete once the recorder (the last clone) is gone
        if let Some(sender) = self.blueprint_sender.take() {
            let _ = sender.join();
        }
    }
}

/// The series the recorder derives from the rope state, see [`series`].
fn rope_series(rope: &RopeFrame) -> [(&'static str, f64); 6] {
    let guide_from_attachment = rope.guide_exit_world_m - rope.attachment_world_m;
    let length_m = guide_from_attachment.norm();
    let vertical_n = if length_m > 0.0 {
        rope.tension_n * guide_from_attachment.z / length_m
    } else {
        0.0
    };
    [
        (series::RADIAL_OFFSET_M, guide_from_attachment.xy().norm()),
        (series::RADIAL_FORCE_N, rope.error_force_world_n.xy().norm()),
        (series::VERTICAL_FORCE_N, -rope.error_force_world_n.z),
        (series::TENSION_N, rope.tension_n),
        (series::OFFLOAD_VERTICAL_N, vertical_n),
        (series::SPRING_EXTENSION_M, rope.spring_extension_m),
    ]
}

/// Checks an entity-path prefix or series name: 1 to 64 characters from
/// `[A-Za-z0-9_-]`, parts separated by single `/`.
fn validate_name(what: &'static str, value: &str) -> Result<(), RecordError> {
    let ok = (1..=64).contains(&value.len())
        && value.split('/').all(|part| {
            !part.is_empty()
                && part
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        });
    if ok {
        Ok(())
    } else {
        Err(RecordError::InvalidName {
            what,
            value: value.to_owned(),
        })
    }
}

fn to_f32(p: &Vector3<f64>) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

fn point_f32(p: &Point3<f64>) -> [f32; 3] {
    to_f32(&p.coords)
}

/// A rerun quaternion (x, y, z, w) from a nalgebra rotation.
fn quat_f32(q: &UnitQuaternion<f64>) -> Quaternion {
    let c = q.coords; // nalgebra stores (i, j, k, w)
    Quaternion::from_xyzw([c.x as f32, c.y as f32, c.z as f32, c.w as f32])
}

/// Logs the static shapes of one link, batched per shape kind.
fn log_link_shapes(
    stream: &RecordingStream,
    entity: &EntityPath,
    link: &LinkVisual,
) -> Result<(), RecordError> {
    #[derive(Default)]
    struct Batch {
        centers: Vec<[f32; 3]>,
        quats: Vec<Quaternion>,
        colors: Vec<Color>,
        sizes: Vec<[f32; 3]>,
        radii: Vec<f32>,
        lengths: Vec<f32>,
    }
    impl Batch {
        fn push(&mut self, center: [f32; 3], iso: &Isometry3<f64>, rgba: [u8; 4]) {
            self.centers.push(center);
            self.quats.push(quat_f32(&iso.rotation));
            let [r, g, b, a] = rgba;
            self.colors.push(Color::from_unmultiplied_rgba(r, g, b, a));
        }
    }
    let (mut boxes, mut cylinders, mut spheres, mut capsules) = Default::default();
    let (boxes, cylinders, spheres, capsules): (&mut Batch, &mut Batch, &mut Batch, &mut Batch) =
        (&mut boxes, &mut cylinders, &mut spheres, &mut capsules);
    for visual in &link.shapes {
        let iso = &visual.link_from_shape;
        let center = to_f32(&iso.translation.vector);
        match visual.shape {
            LinkShape::Box { half_extents_m } => {
                boxes.push(center, iso, visual.color_rgba);
                boxes.sizes.push(to_f32(&half_extents_m));
            }
            LinkShape::Cylinder { radius_m, length_m } => {
                cylinders.push(center, iso, visual.color_rgba);
                cylinders.radii.push(radius_m as f32);
                cylinders.lengths.push(length_m as f32);
            }
            LinkShape::Sphere { radius_m } => {
                spheres.push(center, iso, visual.color_rgba);
                spheres.radii.push(radius_m as f32);
            }
            LinkShape::Capsule { radius_m, length_m } => {
                // rerun's capsule starts at its origin and runs along +z.
                let start = iso * Point3::new(0.0, 0.0, -0.5 * length_m);
                capsules.push(point_f32(&start), iso, visual.color_rgba);
                capsules.radii.push(radius_m as f32);
                capsules.lengths.push(length_m as f32);
            }
        }
    }
    if !boxes.centers.is_empty() {
        stream.log_static(
            entity.clone(),
            &Boxes3D::from_half_sizes(boxes.sizes.iter().copied())
                .with_centers(boxes.centers.iter().copied())
                .with_quaternions(boxes.quats.iter().copied())
                .with_colors(boxes.colors.iter().copied())
                .with_fill_mode(FillMode::Solid),
        )?;
    }
    if !cylinders.centers.is_empty() {
        stream.log_static(
            entity.clone(),
            &Cylinders3D::from_lengths_and_radii(
                cylinders.lengths.iter().copied(),
                cylinders.radii.iter().copied(),
            )
            .with_centers(cylinders.centers.iter().copied())
            .with_quaternions(cylinders.quats.iter().copied())
            .with_colors(cylinders.colors.iter().copied())
            .with_fill_mode(FillMode::Solid),
        )?;
    }
    if !spheres.centers.is_empty() {
        stream.log_static(
            entity.clone(),
            &Ellipsoids3D::from_centers_and_radii(
                spheres.centers.iter().copied(),
                spheres.radii.iter().copied(),
            )
            .with_colors(spheres.colors.iter().copied())
            .with_fill_mode(FillMode::Solid),
        )?;
    }
    if !capsules.centers.is_empty() {
        stream.log_static(
            entity.clone(),
            &Capsules3D::from_lengths_and_radii(
                capsules.lengths.iter().copied(),
                capsules.radii.iter().copied(),
            )
            .with_translations(capsules.centers.iter().copied())
            .with_quaternions(capsules.quats.iter().copied())
            .with_colors(capsules.colors.iter().copied())
            .with_fill_mode(FillMode::Solid),
        )?;
    }
    Ok(())
}

/// Buffered `Transform3D` rows of one entity.
struct PoseTrack {
    entity: EntityPath,
    times: Vec<f64>,
    translations: Vec<[f32; 3]>,
    quats: Vec<[f32; 4]>,
}

impl PoseTrack {
    fn new(entity: EntityPath) -> Self {
        Self {
            entity,
            times: Vec::new(),
            translations: Vec::new(),
            quats: Vec::new(),
        }
    }

    fn push(&mut self, t_s: f64, world_from_link: &Isometry3<f64>) {
        self.times.push(t_s);
        self.translations
            .push(to_f32(&world_from_link.translation.vector));
        self.quats.push(quat_f32(&world_from_link.rotation).xyzw());
    }

    fn push_translation(&mut self, t_s: f64, translation: [f32; 3]) {
        self.times.push(t_s);
        self.translations.push(translation);
    }

    fn send(&mut self, stream: &RecordingStream) -> Result<(), RecordError> {
        if self.times.is_empty() {
            return Ok(());
        }
        let mut transform =
            Transform3D::update_fields().with_many_translation(self.translations.drain(..));
        if !self.quats.is_empty() {
            transform =
                transform.with_many_quaternion(self.quats.drain(..).map(Quaternion::from_xyzw));
        }
        stream.send_columns(
            self.entity.clone(),
            [TimeColumn::new_duration_secs(
                SIM_TIMELINE,
                self.times.drain(..),
            )],
            transform.columns_of_unit_batches()?,
        )?;
        Ok(())
    }
}

/// Buffered rope, spring bar and force arrows.
struct RopeTrack {
    rope: EntityPath,
    springs: EntityPath,
    tension: EntityPath,
    error: EntityPath,
    times: Vec<f64>,
    rope_strips: Vec<[[f32; 3]; 2]>,
    spring_strips: Vec<[[f32; 3]; 2]>,
    arrow_origins: Vec<[f32; 3]>,
    tension_vectors: Vec<[f32; 3]>,
    error_vectors: Vec<[f32; 3]>,
}

impl RopeTrack {
    fn new(join: &impl Fn(&str) -> EntityPath) -> Self {
        Self {
            rope: join("rope"),
            springs: join("springs"),
            tension: join("forces/tension"),
            error: join("forces/error"),
            times: Vec::new(),
            rope_strips: Vec::new(),
            spring_strips: Vec::new(),
            arrow_origins: Vec::new(),
            tension_vectors: Vec::new(),
            error_vectors: Vec::new(),
        }
    }

    fn push(&mut self, t_s: f64, rope: &RopeFrame, params: &RecorderParams) {
        let guide = rope.guide_exit_world_m;
        let attachment = rope.attachment_world_m;
        self.times.push(t_s);
        self.rope_strips
            .push([point_f32(&guide), point_f32(&attachment)]);

        let top = guide + Vector3::from(params.spring_bar_offset_m);
        let bottom = top - Vector3::z() * rope.spring_extension_m;
        self.spring_strips
            .push([point_f32(&top), point_f32(&bottom)]);

        self.arrow_origins.push(point_f32(&attachment));
        let direction = (guide - attachment)
            .try_normalize(0.0)
            .unwrap_or_else(Vector3::z);
        self.tension_vectors.push(to_f32(
            &(direction * (rope.tension_n / params.tension_arrow_n_per_m)),
        ));
        self.error_vectors.push(to_f32(
            &(rope.error_force_world_n / params.error_arrow_n_per_m),
        ));
    }

    fn send(&mut self, stream: &RecordingStream) -> Result<(), RecordError> {
        if self.times.is_empty() {
            return Ok(());
        }
        let time = TimeColumn::new_duration_secs(SIM_TIMELINE, self.times.drain(..));
        stream.send_columns(
            self.rope.clone(),
            [time.clone()],
            LineStrips3D::update_fields()
                .with_strips(self.rope_strips.drain(..))
                .columns_of_unit_batches()?,
        )?;
        stream.send_columns(
            self.springs.clone(),
            [time.clone()],
            LineStrips3D::update_fields()
                .with_strips(self.spring_strips.drain(..))
                .columns_of_unit_batches()?,
        )?;
        stream.send_columns(
            self.tension.clone(),
            [time.clone()],
            Arrows3D::update_fields()
                .with_origins(self.arrow_origins.iter().copied())
                .with_vectors(self.tension_vectors.drain(..))
                .columns_of_unit_batches()?,
        )?;
        stream.send_columns(
            self.error.clone(),
            [time],
            Arrows3D::update_fields()
                .with_origins(self.arrow_origins.drain(..))
                .with_vectors(self.error_vectors.drain(..))
                .columns_of_unit_batches()?,
        )?;
        Ok(())
    }
}

/// Buffered values of one time series.
struct ScalarTrack {
    name: &'static str,
    entity: EntityPath,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl ScalarTrack {
    fn send(&mut self, stream: &RecordingStream) -> Result<(), RecordError> {
        if self.times.is_empty() {
            return Ok(());
        }
        stream.send_columns(
            self.entity.clone(),
            [TimeColumn::new_duration_secs(
                SIM_TIMELINE,
                self.times.drain(..),
            )],
            Scalars::new(self.values.drain(..)).columns_of_unit_batches()?,
        )?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_checked() {
        assert!(validate_name("prefix", "rig").is_ok());
        assert!(validate_name("series name", "power/total_w").is_ok());
        for bad in ["", "/rig", "rig/", "a//b", "with space", "ä"] {
            assert!(validate_name("prefix", bad).is_err(), "{bad:?} accepted");
        }
    }

    #[test]
    fn rope_series_match_the_closed_forms() {
        // Attachment r = 0.15 m beside the guide, h = 1.9 m below it (paper's bound).
        let (r_m, h_m, tension_n) = (0.15, 1.9, 117.2);
        let length_m = f64::hypot(r_m, h_m);
        let guide = Point3::new(0.0, 0.0, 2.2);
        let attachment = Point3::new(r_m, 0.0, 2.2 - h_m);
        let rope_force = (guide - attachment) / length_m * tension_n;
        let rope = RopeFrame {
            guide_exit_world_m: guide,
            attachment_world_m: attachment,
            tension_n,
            error_force_world_n: rope_force - Vector3::z() * tension_n,
            spring_extension_m: 0.4,
        };
        let values: HashMap<_, _> = rope_series(&rope).into_iter().collect();
        let close = |a: f64, b: f64| (a - b).abs() < 1e-9;
        assert!(close(values[series::RADIAL_OFFSET_M], r_m));
        // Paper: F_r = F r / sqrt(r² + h²), F_z = F (1 − h / sqrt(r² + h²)).
        assert!(close(
            values[series::RADIAL_FORCE_N],
            tension_n * r_m / length_m
        ));
        assert!(close(
            values[series::VERTICAL_FORCE_N],
            tension_n * (1.0 - h_m / length_m)
        ));
        assert!(close(
            values[series::OFFLOAD_VERTICAL_N],
            tension_n * h_m / length_m
        ));
        assert!(close(values[series::TENSION_N], tension_n));
        assert!(close(values[series::SPRING_EXTENSION_M], 0.4));
        // The paper's stated bound: F_r ≤ 9.27 N and F_z < 0.37 N at r = 0.15 m.
        assert!(values[series::RADIAL_FORCE_N] <= 9.27);
        assert!(values[series::VERTICAL_FORCE_N] < 0.37);
    }
}
