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
    Arrows3D, Asset3D, Boxes3D, Capsules3D, Color, Cylinders3D, Ellipsoids3D, EntityPath,
    EntityPathPart, LineStrips3D, Points3D, Quaternion, RecordingStream, RecordingStreamBuilder,
    Scalars, SeriesLines, TextLog, TimeColumn, Transform3D, ViewCoordinates,
};

use super::blueprint::{Layout, send_blueprint};
use super::frame::{
    EventLevel, GantryVisual, LinkShape, LinkVisual, MESH_EXTENSIONS, RopeFrame, StepFrame,
};
use super::{RecordError, RecorderParams, SIM_TIMELINE, series};

/// Line radius of the rope, m.
const ROPE_RADIUS_M: f32 = 0.004;
/// Line radius of the spring-extension bar, m.
const SPRING_BAR_RADIUS_M: f32 = 0.02;
/// Shaft radius of the force arrows, m.
const ARROW_RADIUS_M: f32 = 0.008;
/// The entity (below the prefix) that moves with the gantry at
/// [`CAMERA_TARGET_HEIGHT_SHARE`] of its height, for the camera to follow.
pub const CAMERA_TARGET: &str = "gantry/camera_target";
/// Height of [`CAMERA_TARGET`] as a share of the gantry's height.
pub const CAMERA_TARGET_HEIGHT_SHARE: f64 = 0.45;

/// Radius of the markers where the feet touch the floor, m.
const CONTACT_RADIUS_M: f32 = 0.03;

/// Colours of the scene, sRGB: each role its own hue.
pub mod colors {
    /// The rope (Dyneema is white).
    pub const ROPE: [u8; 3] = [235, 235, 235];
    /// The spring-extension bar.
    pub const SPRINGS: [u8; 3] = [60, 200, 90];
    /// The tension arrow.
    pub const TENSION: [u8; 3] = [40, 120, 240];
    /// The horizontal error-force arrow F_ε,r.
    pub const RADIAL_ERROR: [u8; 3] = [220, 60, 220];
    /// The vertical offload-error arrow.
    pub const OFFLOAD_ERROR: [u8; 3] = [235, 45, 45];
    /// The gantry frame.
    pub const GANTRY: [u8; 3] = [150, 150, 150];
    /// Feet in contact with the floor.
    pub const CONTACT: [u8; 3] = [40, 225, 225];
    /// Reference lines in the plots.
    pub const REFERENCE: [u8; 3] = [170, 170, 170];
}

fn rgb([r, g, b]: [u8; 3]) -> Color {
    Color::from_rgb(r, g, b)
}

/// Opens an `.rrd` file for writing and sends the blueprint `layout` for the
/// runs that will be logged into it under `layout.prefixes`.
///
/// Use it with [`Recorder::with_stream`] to put several runs in one file; the file
/// is complete once the last clone of the returned stream is dropped (or after
/// [`RecordingStream::finalize_deferred_sinks`]). Recording is enabled even when
/// the `RERUN` environment variable says otherwise: a run asked for a file.
pub fn open_stream(
    path: &Path,
    application_id: &str,
    layout: &Layout,
) -> Result<RecordingStream, RecordError> {
    let (stream, application_id) = open_file(path, application_id, &layout.prefixes)?;
    send_blueprint(&stream, &application_id, layout)?;
    Ok(stream)
}

/// Opens the file, without a blueprint.
fn open_file(
    path: &Path,
    application_id: &str,
    prefixes: &[String],
) -> Result<(RecordingStream, rerun::ApplicationId), RecordError> {
    for prefix in prefixes {
        validate_name("prefix", prefix)?;
    }
    let application_id = rerun::ApplicationId::try_new(application_id)
        .map_err(|_| RecordError::EmptyApplicationId)?;
    let stream = RecordingStreamBuilder::new(application_id.clone())
        .enabled(true)
        .save(path)
        .map_err(|source| RecordError::Create {
            path: path.to_path_buf(),
            source,
        })?;
    Ok((stream, application_id))
}

/// Records one run under an entity-path prefix. See the module docs of
/// [`crate::record`] for the entity layout.
pub struct Recorder {
    stream: RecordingStream,
    /// Whether [`Recorder::finish`] finalises the file (true for [`Recorder::create`]).
    owns_stream: bool,
    /// The thread sending the blueprint ([`Recorder::create`]), joined before the
    /// file is finalised.
    blueprint_sender: Option<std::thread::JoinHandle<Result<(), RecordError>>>,
    /// Whether legend labels start with the prefix (runs sharing a stream).
    label_prefix: bool,
    /// The blueprint sent ([`Recorder::create`]), sent again with the event log
    /// when events were logged.
    layout: Option<(rerun::ApplicationId, Layout)>,
    events_logged: bool,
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
    contacts: ContactTrack,
    references: Vec<(EntityPath, f64)>,
    /// Earliest and latest time logged, s.
    time_range_s: Option<(f64, f64)>,
}

impl Recorder {
    /// Creates `path` (an `.rrd` file) with the blueprint `layout` for this one
    /// run and returns a recorder logging under `prefix` (e.g. `"rig"`;
    /// `layout.prefixes` is replaced by it).
    ///
    /// The blueprint is serialised on its own thread (rerun builds it through an
    /// in-memory recording of its own, ≈ 6 ms, a third of a short run's whole
    /// recording cost), so that it overlaps the simulation; [`Recorder::finish`]
    /// waits for it before completing the file, and sends it again with an
    /// event log if events were logged. The viewer applies the last blueprint
    /// in the file.
    pub fn create(
        path: &Path,
        application_id: &str,
        prefix: &str,
        mut layout: Layout,
    ) -> Result<Self, RecordError> {
        layout.prefixes = vec![prefix.to_owned()];
        let (stream, application_id) = open_file(path, application_id, &layout.prefixes)?;
        let mut recorder = Self::with_stream(stream.clone(), prefix)?;
        recorder.owns_stream = true;
        recorder.label_prefix = false;
        let (app, sent) = (application_id.clone(), layout.clone());
        recorder.blueprint_sender = Some(std::thread::spawn(move || {
            send_blueprint(&stream, &app, &sent)
        }));
        recorder.layout = Some((application_id, layout));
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
            layout: None,
            label_prefix: true,
            events_logged: false,
            prefix_name: prefix.to_owned(),
            params: RecorderParams::default(),
            geometry_logged: false,
            steps_buffered: 0,
            links: Vec::new(),
            gantry: PoseTrack::new(join("gantry")),
            rope: RopeTrack::new(&join),
            scalars: Vec::new(),
            scalar_index: HashMap::new(),
            contacts: ContactTrack::new(join("contacts")),
            references: Vec::new(),
            time_range_s: None,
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
        // the arrows' labels state the scales
        self.log_static_styles()?;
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

    /// Logs the robot's shapes and meshes, once, before the first step. Link
    /// `i` of `links` becomes `<prefix>/robot/<links[i].name>` and is moved by
    /// the `(i, world_from_link)` entries of [`StepFrame::link_poses`]; its mesh
    /// `k` is the child `<prefix>/robot/<name>/mesh_<k>`, placed (and scaled)
    /// on the link by a static transform.
    ///
    /// Meshes are checked before anything is logged: one that rerun cannot
    /// draw ([`MESH_EXTENSIONS`]) or that cannot be read is an error naming
    /// the link and the file.
    pub fn log_robot_geometry(&mut self, links: &[LinkVisual]) -> Result<(), RecordError> {
        if self.geometry_logged || self.steps_buffered > 0 {
            return Err(RecordError::GeometryAlreadyLogged);
        }
        let mut seen = std::collections::HashSet::new();
        let mut assets = Vec::with_capacity(links.len());
        for link in links {
            if !seen.insert(link.name.as_str()) {
                return Err(RecordError::DuplicateLinkName {
                    name: link.name.clone(),
                });
            }
            let mut link_assets = Vec::with_capacity(link.meshes.len());
            for mesh in &link.meshes {
                let drawable = mesh
                    .path
                    .extension()
                    .and_then(|e| e.to_str())
                    .is_some_and(|e| MESH_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
                if !drawable {
                    return Err(RecordError::MeshFormat {
                        link: link.name.clone(),
                        path: mesh.path.clone(),
                    });
                }
                let asset = Asset3D::from_file_path(&mesh.path).map_err(|source| {
                    RecordError::MeshRead {
                        link: link.name.clone(),
                        path: mesh.path.clone(),
                        source,
                    }
                })?;
                let [r, g, b, a] = mesh.color_rgba;
                link_assets.push(
                    asset.with_albedo_factor(rerun::Rgba32::from_unmultiplied_rgba(r, g, b, a)),
                );
            }
            assets.push(link_assets);
        }
        let robot = self.prefix.join(&EntityPath::from("robot"));
        for (link, link_assets) in links.iter().zip(assets) {
            let entity = robot.join(&EntityPath::new(vec![EntityPathPart::new(
                link.name.as_str(),
            )]));
            log_link_shapes(&self.stream, &entity, link)?;
            for (k, (mesh, asset)) in link.meshes.iter().zip(link_assets).enumerate() {
                let child = entity.join(&EntityPath::from(format!("mesh_{k}").as_str()));
                let iso = &mesh.link_from_mesh;
                let [sx, sy, sz] = mesh.scale;
                self.stream.log_static(
                    child.clone(),
                    &Transform3D::from_translation(to_f32(&iso.translation.vector))
                        .with_quaternion(quat_f32(&iso.rotation))
                        .with_scale([sx as f32, sy as f32, sz as f32]),
                )?;
                self.stream.log_static(child, &asset)?;
            }
            self.links.push(PoseTrack::new(entity));
        }
        self.geometry_logged = true;
        Ok(())
    }

    /// Logs `robot/<link>/camera_target` (below the prefix; `link` is an
    /// index of [`Recorder::log_robot_geometry`]'s links): a point without
    /// geometry at `offset_m` in the link's frame, which moves with the link,
    /// for a camera to follow without zooming to the link's own shapes.
    pub fn log_link_camera_target(
        &self,
        link: usize,
        offset_m: [f64; 3],
    ) -> Result<(), RecordError> {
        let known = self.links.len();
        let track = self
            .links
            .get(link)
            .ok_or(RecordError::UnknownLink { index: link, known })?;
        self.stream.log_static(
            track.entity.join(&EntityPath::from("camera_target")),
            &Transform3D::from_translation(offset_m.map(|x| x as f32)),
        )?;
        Ok(())
    }

    /// Logs the gantry outline (static); its position comes with each step.
    /// Also logs [`CAMERA_TARGET`] below the gantry: a point without geometry
    /// at [`CAMERA_TARGET_HEIGHT_SHARE`] of its height, which moves with it,
    /// for a camera to follow.
    pub fn log_gantry_geometry(&self, gantry: &GantryVisual) -> Result<(), RecordError> {
        let [hx, hy] = gantry.half_footprint_m;
        let half_z = 0.5 * gantry.height_m;
        self.stream.log_static(
            self.gantry.entity.join(&EntityPath::from(
                CAMERA_TARGET.trim_start_matches("gantry/"),
            )),
            &Transform3D::from_translation([
                0.0,
                0.0,
                (CAMERA_TARGET_HEIGHT_SHARE * gantry.height_m) as f32,
            ]),
        )?;
        self.stream.log_static(
            self.gantry.entity.clone(),
            &Boxes3D::from_centers_and_half_sizes([[0.0, 0.0, half_z]], [[hx, hy, half_z]])
                .with_fill_mode(FillMode::MajorWireframe)
                .with_colors([rgb(colors::GANTRY)])
                .with_radii([0.01]),
        )?;
        Ok(())
    }

    /// Buffers one control step at simulation time `t_s` (seconds on the
    /// `sim_time` timeline). Every `flush_every_steps` steps the buffers are sent.
    pub fn log_step(&mut self, t_s: f64, frame: &StepFrame) -> Result<(), RecordError> {
        self.note_time(t_s)?;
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
        }
        if self.geometry_logged || !frame.contact_points_world_m.is_empty() {
            self.contacts.push(t_s, &frame.contact_points_world_m);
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

    /// Buffers time-series values at `t_s`, e.g. samples taken faster than
    /// the control steps (`(name, value)` as in [`StepFrame::scalars`]). They
    /// are sent with the steps' buffers.
    pub fn log_scalars(
        &mut self,
        t_s: f64,
        values: &[(&'static str, f64)],
    ) -> Result<(), RecordError> {
        self.note_time(t_s)?;
        for (slot, &(name, value)) in values.iter().enumerate() {
            self.push_scalar(slot, name, t_s, value)?;
        }
        Ok(())
    }

    /// A reference line in a plot: the constant `value` under the series
    /// `name` (e.g. `"offload/required_n"`), drawn grey over the whole time
    /// range logged (sent at [`Recorder::finish`]).
    pub fn log_reference(&mut self, name: &'static str, value: f64) -> Result<(), RecordError> {
        validate_name("series name", name)?;
        let entity = self
            .prefix
            .join(&EntityPath::from("plots"))
            .join(&EntityPath::from(name));
        self.stream.log_static(
            entity.clone(),
            &SeriesLines::new()
                .with_names([self.label(name)])
                .with_colors([rgb(colors::REFERENCE)])
                .with_widths([1.0]),
        )?;
        self.references.push((entity, value));
        Ok(())
    }

    /// The legend label of series `name`: its short label, after the prefix
    /// when runs share the stream.
    fn label(&self, name: &str) -> String {
        if self.label_prefix {
            format!("{}: {}", self.prefix_name, series::label(name))
        } else {
            series::label(name).to_owned()
        }
    }

    fn note_time(&mut self, t_s: f64) -> Result<(), RecordError> {
        if !t_s.is_finite() {
            return Err(RecordError::NonFiniteTime { t_s });
        }
        self.time_range_s = Some(match self.time_range_s {
            None => (t_s, t_s),
            Some((lo, hi)) => (lo.min(t_s), hi.max(t_s)),
        });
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
        self.events_logged = true;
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
        self.contacts.send(&self.stream)?;
        for track in &mut self.scalars {
            track.send(&self.stream)?;
        }
        self.steps_buffered = 0;
        Ok(())
    }

    /// Sends the reference lines over the time range logged so far.
    fn send_references(&mut self) -> Result<(), RecordError> {
        let Some((lo, hi)) = self.time_range_s else {
            return Ok(());
        };
        for (entity, value) in self.references.drain(..) {
            self.stream.send_columns(
                entity,
                [TimeColumn::new_duration_secs(SIM_TIMELINE, [lo, hi])],
                Scalars::new([value, value]).columns_of_unit_batches()?,
            )?;
        }
        Ok(())
    }

    /// Sends what is buffered, waits until the file sink has written it, and, for
    /// a recorder from [`Recorder::create`], completes the file.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.flush()?;
        self.send_references()?;
        if let Some(sender) = self.blueprint_sender.take() {
            sender.join().map_err(|_| RecordError::BlueprintThread)??;
        }
        if self.events_logged
            && let Some((application_id, layout)) = &self.layout
            && !layout.events
        {
            let layout = Layout {
                events: true,
                ..layout.clone()
            };
            send_blueprint(&self.stream, application_id, &layout)?;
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
            &SeriesLines::new().with_names([self.label(name)]),
        )?;
        let capacity = self.params.flush_every_steps;
        self.scalars.push(ScalarTrack {
            name,
            entity,
            times: Vec::with_capacity(capacity),
            values: Vec::with_capacity(capacity),
        });
        let index = self.scalars.len() - 1;
        self.scalar_index.insert(name, index);
        Ok(index)
    }

    fn log_static_styles(&self) -> Result<(), RecordError> {
        let p = &self.params;
        self.stream
            .log_static(self.prefix.clone(), &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        self.stream.log_static(
            self.rope.rope.clone(),
            &LineStrips3D::update_fields()
                .with_radii([ROPE_RADIUS_M])
                .with_colors([rgb(colors::ROPE)]),
        )?;
        self.stream.log_static(
            self.rope.springs.clone(),
            &LineStrips3D::update_fields()
                .with_radii([SPRING_BAR_RADIUS_M])
                .with_colors([rgb(colors::SPRINGS)])
                .with_labels([format!("{}, 1 m per m", p.tensioner_label)])
                .with_show_labels(false),
        )?;
        for (entity, color, label) in [
            (
                &self.rope.tension,
                colors::TENSION,
                format!("tension T, {} N per m", p.tension_arrow_n_per_m),
            ),
            (
                &self.rope.radial_error,
                colors::RADIAL_ERROR,
                format!("F_ε,r, {} N per m", p.radial_error_arrow_n_per_m),
            ),
            (
                &self.rope.offload_error,
                colors::OFFLOAD_ERROR,
                format!(
                    "offload error F_v − F_req, {} N per m",
                    p.offload_error_arrow_n_per_m
                ),
            ),
        ] {
            self.stream.log_static(
                entity.clone(),
                &Arrows3D::update_fields()
                    .with_radii([ARROW_RADIUS_M])
                    .with_colors([rgb(color)])
                    .with_labels([label])
                    .with_show_labels(false),
            )?;
        }
        self.stream.log_static(
            self.contacts.entity.clone(),
            &Points3D::update_fields()
                .with_radii([CONTACT_RADIUS_M])
                .with_colors([rgb(colors::CONTACT)]),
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
        if self.steps_buffered > 0 || self.scalars.iter().any(|s| !s.times.is_empty()) {
            let _ = self.flush();
        }
        let _ = self.send_references();
        // the blueprint thread holds a clone of the stream: wait for it, so that
        // the file is complete once the recorder (the last clone) is gone
        if let Some(sender) = self.blueprint_sender.take() {
            let _ = sender.join();
        }
    }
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
    radial_error: EntityPath,
    offload_error: EntityPath,
    times: Vec<f64>,
    rope_strips: Vec<[[f32; 3]; 2]>,
    spring_strips: Vec<[[f32; 3]; 2]>,
    arrow_origins: Vec<[f32; 3]>,
    tension_vectors: Vec<[f32; 3]>,
    radial_error_vectors: Vec<[f32; 3]>,
    offload_error_origins: Vec<[f32; 3]>,
    offload_error_vectors: Vec<[f32; 3]>,
}

impl RopeTrack {
    fn new(join: &impl Fn(&str) -> EntityPath) -> Self {
        Self {
            rope: join("rope"),
            springs: join("springs"),
            tension: join("forces/tension"),
            radial_error: join("forces/radial_error"),
            offload_error: join("forces/offload_error"),
            times: Vec::new(),
            rope_strips: Vec::new(),
            spring_strips: Vec::new(),
            arrow_origins: Vec::new(),
            tension_vectors: Vec::new(),
            radial_error_vectors: Vec::new(),
            offload_error_origins: Vec::new(),
            offload_error_vectors: Vec::new(),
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
        let error = rope.error_force_world_n;
        self.radial_error_vectors.push(to_f32(
            &(Vector3::new(error.x, error.y, 0.0) / params.radial_error_arrow_n_per_m),
        ));
        let base = attachment + Vector3::from(params.offload_error_arrow_offset_m);
        let (origin, vector) = offload_error_arrow(&base, error.z, params);
        self.offload_error_origins.push(point_f32(&origin));
        self.offload_error_vectors.push(to_f32(&vector));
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
            self.radial_error.clone(),
            [time.clone()],
            Arrows3D::update_fields()
                .with_origins(self.arrow_origins.drain(..))
                .with_vectors(self.radial_error_vectors.drain(..))
                .columns_of_unit_batches()?,
        )?;
        stream.send_columns(
            self.offload_error.clone(),
            [time],
            Arrows3D::update_fields()
                .with_origins(self.offload_error_origins.drain(..))
                .with_vectors(self.offload_error_vectors.drain(..))
                .columns_of_unit_batches()?,
        )?;
        Ok(())
    }
}

/// The vertical offload-error arrow at `attachment` for the vertical part
/// `error_z_n` of the error force (rope force − required offload), N: its
/// origin and vector, m. A surplus (error_z > 0, the rope lifts more than
/// required) starts at the attachment and points up; a shortfall (the missing
/// lift acts as a push down on the robot) points down and ends at the
/// attachment. Either way the arrow stays above the attachment, so it never
/// goes through the floor.
fn offload_error_arrow(
    attachment: &Point3<f64>,
    error_z_n: f64,
    params: &RecorderParams,
) -> (Point3<f64>, Vector3<f64>) {
    let vector = Vector3::z() * (error_z_n / params.offload_error_arrow_n_per_m);
    if error_z_n >= 0.0 {
        (*attachment, vector)
    } else {
        (attachment - vector, vector)
    }
}

/// Buffered contact markers: a variable number of points per step.
struct ContactTrack {
    entity: EntityPath,
    times: Vec<f64>,
    counts: Vec<usize>,
    points: Vec<[f32; 3]>,
}

impl ContactTrack {
    fn new(entity: EntityPath) -> Self {
        Self {
            entity,
            times: Vec::new(),
            counts: Vec::new(),
            points: Vec::new(),
        }
    }

    fn push(&mut self, t_s: f64, points: &[Point3<f64>]) {
        self.times.push(t_s);
        self.counts.push(points.len());
        self.points.extend(points.iter().map(point_f32));
    }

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
            Points3D::update_fields()
                .with_positions(self.points.drain(..))
                .columns(self.counts.iter().copied())?,
        )?;
        self.counts.clear();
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
    fn offload_error_arrows_stay_above_the_attachment() {
        let params = RecorderParams::default();
        let attachment = Point3::new(1.0, 0.5, 0.35);
        for error_z_n in [-25.0, -1.0, 0.0, 3.0, 25.0] {
            let (origin, vector) = offload_error_arrow(&attachment, error_z_n, &params);
            let tip = origin + vector;
            // length to scale, vertical, the attachment at one end, nothing below it
            assert!(
                (vector.norm() - error_z_n.abs() / params.offload_error_arrow_n_per_m).abs()
                    < 1e-12
            );
            assert!(vector.x == 0.0 && vector.y == 0.0);
            assert!(origin == attachment || tip == attachment);
            assert!(origin.z >= attachment.z && tip.z >= attachment.z);
            // the arrow points the way the force acts on the robot
            assert!(vector.z * error_z_n >= 0.0);
        }
    }
}
