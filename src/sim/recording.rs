//! Feeding a run to the rerun recorder ([`crate::record`]): the robot's
//! visuals once, then per control step the link poses, the rope, the gantry,
//! the feet in contact and the force arrows (held over the control period),
//! and per sample (`output.sample_rate_hz`) the plots.
//!
//! # How the robot is drawn
//!
//! Each link is drawn from its visuals (URDF `<visual>`, the built-in robot's
//! shapes): primitives as shapes, STL / OBJ / glTF / GLB meshes as rerun
//! `Asset3D`s. A link with no visual, or whose meshes cannot be drawn (not
//! found, or a format rerun does not read, e.g. COLLADA), is drawn as a
//! skeleton ([`skeleton`]) with its collision primitives; the recording's
//! event log says which links and why. Colours are by role: the base (link 0)
//! light grey, every other link orange; feet in contact get cyan markers.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

use super::coupled::{CoupledSim, StepRecord};
use super::{RecordTarget, SimError};
use crate::record::{
    CAMERA_TARGET, CAMERA_TARGET_HEIGHT_SHARE, Camera, EventLevel, GantryVisual, Layout, LinkShape,
    LinkVisual, MESH_EXTENSIONS, MeshVisual, Recorder, RecorderParams, RopeFrame, ShapeVisual,
    StepFrame, series,
};
use robot::model::{Geometry, Link, RobotModel, VisualGeometry};

/// Application id written into recordings.
pub const APPLICATION_ID: &str = "offload_twin";

/// Half footprint of the gantry drawn in the recording, m (*assumption*: a
/// 1 m × 1 m frame; the gantry's size does not enter the physics).
const GANTRY_HALF_FOOTPRINT_M: [f64; 2] = [0.5, 0.5];

/// Colour of the base link, sRGBA.
const BASE_RGBA: [u8; 4] = [200, 200, 210, 255];
/// Colour of every other link (the legs), sRGBA.
const LEG_RGBA: [u8; 4] = [235, 140, 45, 255];

/// Density of the rod a skeleton bone stands for, kg/m³: its radius is that of
/// a solid rod of the link's mass over the bone's length. *Estimate*: between a
/// hollow aluminium tube and a solid plastic rod.
pub const SKELETON_DENSITY_KG_PER_M3: f64 = 1500.0;
/// Smallest and largest skeleton bone radius, m (*assumption*: thin enough to
/// see the joints, thick enough to see at the rig's scale).
pub const SKELETON_RADIUS_RANGE_M: (f64, f64) = (0.008, 0.05);

/// A recorder, its reusable frame, and the sums that hold the force arrows
/// over a control period.
pub(crate) struct SimRecorder {
    recorder: Recorder,
    frame: StepFrame,
    required_offload_n: f64,
    world_gravity_mps2: f64,
    rigged_mass_kg: f64,
    scalars: Vec<(&'static str, f64)>,
    /// Sum of the rope force on the robot over the samples of this control
    /// period, N, and their tension sum, N, and count.
    held_force_n: Vector3<f64>,
    held_tension_n: f64,
    held_count: usize,
}

impl SimRecorder {
    /// Open the recording `target` asks for (none: `Ok(None)`), sending its
    /// buffers every `batch_steps` control steps, and log the robot's and the
    /// gantry's geometry.
    pub(crate) fn open(
        target: &RecordTarget,
        sim: &CoupledSim,
        duration_s: f64,
        batch_steps: usize,
    ) -> Result<Option<SimRecorder>, SimError> {
        let layout = Layout {
            duration_s: Some(duration_s),
            ..layout(sim)
        };
        let camera = layout.camera.clone();
        let recorder = match target {
            RecordTarget::None => return Ok(None),
            RecordTarget::File { path, prefix } => {
                Recorder::create(path, APPLICATION_ID, prefix, layout)?
            }
            RecordTarget::Stream { stream, prefix } => {
                Recorder::with_stream(stream.clone(), prefix)?
            }
        };
        let recorder = recorder.with_params(RecorderParams {
            flush_every_steps: batch_steps,
            tensioner_label: tensioner_travel(sim).0.to_owned(),
            ..RecorderParams::default()
        })?;
        let mut recorder = recorder;
        let (links, notes) = link_visuals(sim.world().model());
        recorder.log_robot_geometry(&links)?;
        if sim.rig().is_none()
            && let Some(camera) = &camera
        {
            // follow a point at the look-at height above the base, not the
            // base link itself (the viewer zooms onto a tracked link's shapes)
            let base = sim.world().world_from_base().translation.vector;
            recorder.log_link_camera_target(0, [0.0, 0.0, camera.look_at_world_m[2] - base.z])?;
        }
        for note in notes {
            recorder.log_event(0.0, EventLevel::Warn, &note)?;
        }
        if let Some(rig) = sim.rig() {
            recorder.log_gantry_geometry(&GantryVisual {
                half_footprint_m: GANTRY_HALF_FOOTPRINT_M,
                height_m: rig.rig.guide_exit_world_m().z + 0.1,
            })?;
            recorder.log_reference(series::REQUIRED_OFFLOAD_N, sim.required_offload_n())?;
            let params = rig.rig.params();
            if params.offload == rig::OffloadKind::Springs {
                recorder.log_reference(
                    series::RATED_SPRING_FORCE_N,
                    params.spring.rated_total_force_n(),
                )?;
            }
            recorder.log_reference(series::TARGET_GRAVITY_MPS2, sim.target_gravity_mps2())?;
        }
        Ok(Some(SimRecorder {
            recorder,
            frame: StepFrame::default(),
            required_offload_n: sim.required_offload_n(),
            world_gravity_mps2: sim.world_gravity_mps2(),
            rigged_mass_kg: sim.rigged_mass_kg(),
            scalars: Vec::with_capacity(24),
            held_force_n: Vector3::zeros(),
            held_tension_n: 0.0,
            held_count: 0,
        }))
    }

    /// Log one sample's plot values (`output.sample_rate_hz`).
    pub(crate) fn log_sample(&mut self, s: &StepRecord) -> Result<(), SimError> {
        let rope = self.rope_frame(s);
        let values = &mut self.scalars;
        values.clear();
        // total and winding only when the motors are configured
        if let Some(total) = s.power_w() {
            values.push(("power/total_w", total));
        }
        values.push(("power/joint_w", s.joint_power_w));
        if let Some(winding) = s.winding_power_w {
            values.push(("power/winding_w", winding));
        }
        values.extend([
            ("velocity/commanded_x_mps", s.command[0]),
            ("velocity/actual_x_mps", s.actual[0]),
            ("velocity/commanded_y_mps", s.command[1]),
            ("velocity/actual_y_mps", s.actual[1]),
            ("velocity/commanded_yaw_radps", s.command[2]),
            ("velocity/actual_yaw_radps", s.actual[2]),
        ]);
        if let Some(rope) = rope {
            values.extend(series::rope_series(&rope));
            let f = s
                .rig
                .as_ref()
                .map(|r| r.output.force_on_robot_world_n)
                .unwrap_or_default();
            values.push((
                series::EFFECTIVE_GRAVITY_MPS2,
                self.world_gravity_mps2 - f.z / self.rigged_mass_kg,
            ));
            self.held_force_n += f;
            self.held_tension_n += rope.tension_n;
            self.held_count += 1;
        }
        self.recorder.log_scalars(s.t_s, &self.scalars)?;
        Ok(())
    }

    /// The rope as the recorder takes it, from a record's rig state.
    fn rope_frame(&self, r: &StepRecord) -> Option<RopeFrame> {
        let s = r.rig.as_ref()?;
        let o = &s.output;
        Some(RopeFrame {
            guide_exit_world_m: Point3::from(o.guide_exit_world_m),
            attachment_world_m: Point3::from(s.attachment_world_m),
            tension_n: o.tension_robot_side_n,
            error_force_world_n: o.force_on_robot_world_n
                - Vector3::new(0.0, 0.0, self.required_offload_n),
            spring_extension_m: o.spring_extension_m,
        })
    }

    /// Log one control step: the 3D scene, with the force arrows showing the
    /// mean of the samples since the last step (or this step's state when no
    /// sample fell in the period).
    pub(crate) fn log_step(&mut self, sim: &CoupledSim, r: &StepRecord) -> Result<(), SimError> {
        let mut rope = self.rope_frame(r);
        if let Some(rope) = rope.as_mut()
            && self.held_count > 0
        {
            let n = self.held_count as f64;
            rope.tension_n = self.held_tension_n / n;
            rope.error_force_world_n =
                self.held_force_n / n - Vector3::new(0.0, 0.0, self.required_offload_n);
        }
        self.held_force_n = Vector3::zeros();
        self.held_tension_n = 0.0;
        self.held_count = 0;
        let frame = &mut self.frame;
        frame.clear();
        frame
            .link_poses
            .extend(sim.world().world_from_links().into_iter().enumerate());
        frame.rope = rope;
        frame.gantry_position_m = r.rig.as_ref().map(|s| s.output.gantry_position_m.into());
        frame.contact_points_world_m.extend(
            sim.world()
                .foot_contacts()
                .iter()
                .filter(|c| c.in_contact)
                .map(|c| Point3::from(c.point_world_m)),
        );
        self.recorder.log_step(r.t_s, frame)?;
        Ok(())
    }

    /// Log why the run stopped.
    pub(crate) fn log_blow_up(&mut self, t_s: f64, cause: &str) -> Result<(), SimError> {
        self.recorder.log_event(
            t_s,
            EventLevel::Error,
            &format!("simulation stopped at t = {t_s:.4} s: {cause}"),
        )?;
        Ok(())
    }

    /// Flush and complete the recording.
    pub(crate) fn finish(self) -> Result<(), SimError> {
        self.recorder.finish()?;
        Ok(())
    }
}

/// The blueprint of a run: the plot groups it fills, and a camera that frames
/// the rig (or, without one, the robot) and follows the gantry (the robot's
/// base).
fn layout(sim: &CoupledSim) -> Layout {
    let mut groups = vec![series::VELOCITY, series::POWER];
    let camera = match sim.rig() {
        Some(rig) => {
            groups.extend([
                series::OFFLOAD,
                series::OFFLOAD_ERROR,
                series::TILT_ERRORS,
                series::SPRINGS,
                series::RADIAL_OFFSET,
                series::GRAVITY,
            ]);
            let guide = rig.rig.guide_exit_world_m();
            let height_m = guide.z + 0.1;
            // Look at the gantry's camera target from the front left, far
            // enough that the whole height fits rerun's default field of view.
            let gantry = rig.rig.gantry_state().position_m;
            let look_at = [gantry.x, gantry.y, CAMERA_TARGET_HEIGHT_SHARE * height_m];
            Camera {
                eye_world_m: offset(look_at, [1.6, -2.6, 0.55], 1.45 * height_m),
                look_at_world_m: look_at,
                follow: Some(CAMERA_TARGET.to_owned()),
            }
        }
        None => {
            // Look at the middle of the robot's height from far enough that
            // both its height and its length fit: a humanoid's head and a
            // quadruped's whole body (1.6 × the size cut off a G1's head and
            // filled the view with a Go2's base).
            let model = sim.world().model();
            let base = sim.world().world_from_base().translation.vector;
            let (size_m, top_above_base_m) = robot_extent_m(model);
            let top_m = (base.z + top_above_base_m + 0.1).max(0.2);
            let look_at = [base.x, base.y, 0.5 * top_m];
            let frame_m = size_m.max(top_m).max(0.3);
            Camera {
                eye_world_m: offset(look_at, [1.6, -2.6, 0.9], 2.2 * frame_m),
                look_at_world_m: look_at,
                // logged by `SimRecorder::open` (Recorder::log_link_camera_target)
                follow: Some(format!("robot/{}/camera_target", model.links[0].name)),
            }
        }
    };
    Layout {
        prefixes: Vec::new(),
        groups,
        other: false,
        events: false,
        camera: Some(camera),
        duration_s: None,
        tensioner_title: tensioner_travel(sim).1,
    }
}

/// What the tensioner's travel along the rope (`spring_extension_m` of the
/// rig's output) is on this rig: the 3D bar's label and, where it is not a
/// spring pack's extension, the plot's title.
fn tensioner_travel(sim: &CoupledSim) -> (&'static str, Option<&'static str>) {
    match sim.rig().map(|rig| rig.rig.params().offload) {
        Some(rig::OffloadKind::Active) => ("winch payout", Some("winch payout [m]")),
        Some(rig::OffloadKind::Counterweight) => {
            ("counterweight travel", Some("counterweight travel [m]"))
        }
        Some(rig::OffloadKind::Ideal) => (
            "rope travel at the ideal force",
            Some("rope travel at the ideal force [m]"),
        ),
        Some(rig::OffloadKind::Springs) | None => ("spring extension", None),
    }
}

/// `from` moved by `distance_m` along `direction`.
fn offset(from: [f64; 3], direction: [f64; 3], distance_m: f64) -> [f64; 3] {
    let d = Vector3::from(direction).normalize() * distance_m;
    [from[0] + d.x, from[1] + d.y, from[2] + d.z]
}

/// The robot's extent at its default pose, m: the diagonal of the box around
/// its link origins, and the highest link origin above the base's.
fn robot_extent_m(model: &RobotModel) -> (f64, f64) {
    let poses = model.link_poses(&model.default_q).unwrap_or_default();
    let (mut lo, mut hi) = (
        Vector3::repeat(f64::INFINITY),
        Vector3::repeat(f64::NEG_INFINITY),
    );
    for p in &poses {
        lo = lo.inf(&p.translation.vector);
        hi = hi.sup(&p.translation.vector);
    }
    if poses.is_empty() {
        (0.0, 0.0)
    } else {
        ((hi - lo).norm(), hi.z.max(0.0))
    }
}

/// The links as drawn, and a note for each link drawn otherwise than its
/// visuals say.
fn link_visuals(model: &RobotModel) -> (Vec<LinkVisual>, Vec<String>) {
    let mut notes = Vec::new();
    let links = model
        .links
        .iter()
        .enumerate()
        .map(|(i, link)| {
            let color = if i == 0 { BASE_RGBA } else { LEG_RGBA };
            let mut visual = LinkVisual {
                name: link.name.clone(),
                shapes: Vec::new(),
                meshes: Vec::new(),
            };
            let mut undrawn = Vec::new();
            for v in &link.visuals {
                let shape = match &v.geometry {
                    VisualGeometry::Primitive(g) => primitive(g),
                    VisualGeometry::Capsule { radius_m, length_m } => LinkShape::Capsule {
                        radius_m: *radius_m,
                        length_m: *length_m,
                    },
                    VisualGeometry::Mesh {
                        filename,
                        path,
                        scale,
                    } => {
                        match path {
                            Some(p) if drawable(p) => visual.meshes.push(MeshVisual {
                                path: p.clone(),
                                link_from_mesh: v.link_from_visual,
                                scale: *scale,
                                color_rgba: color,
                            }),
                            Some(_) => undrawn.push(format!(
                                "mesh `{filename}` is in a format rerun cannot draw \
                                 (it reads .stl, .obj, .gltf, .glb)"
                            )),
                            None => undrawn.push(format!("mesh `{filename}` was not found")),
                        }
                        continue;
                    }
                };
                visual.shapes.push(ShapeVisual {
                    shape,
                    link_from_shape: v.link_from_visual,
                    color_rgba: color,
                });
            }
            if visual.shapes.is_empty() && visual.meshes.is_empty() {
                visual.shapes = skeleton(model, i, color);
                if !undrawn.is_empty() {
                    notes.push(format!(
                        "link `{}`: {}; drawn as a skeleton with its collision shapes",
                        link.name,
                        undrawn.join(", ")
                    ));
                }
            }
            visual
        })
        .collect();
    (links, notes)
}

fn drawable(path: &std::path::Path) -> bool {
    path.extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| MESH_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
}

fn primitive(g: &Geometry) -> LinkShape {
    match *g {
        Geometry::Box { size_m } => LinkShape::Box {
            half_extents_m: Vector3::from(size_m) * 0.5,
        },
        Geometry::Sphere { radius_m } => LinkShape::Sphere { radius_m },
        Geometry::Cylinder { radius_m, length_m } => LinkShape::Cylinder { radius_m, length_m },
    }
}

/// A link drawn without visuals: its collision primitives, and a bone (a
/// capsule) from the link's origin, its parent joint, to each child joint; a
/// link without children (a foot) gets one bone to the farthest of its
/// collision shapes' centres, or to twice its centre of mass. The bone radius
/// is that of a solid rod of the link's mass and density
/// [`SKELETON_DENSITY_KG_PER_M3`] over the bones' length, within
/// [`SKELETON_RADIUS_RANGE_M`].
pub fn skeleton(model: &RobotModel, link: usize, color_rgba: [u8; 4]) -> Vec<ShapeVisual> {
    let l: &Link = &model.links[link];
    let mut ends: Vec<Vector3<f64>> = model
        .joints
        .iter()
        .filter(|j| j.parent == link)
        .map(|j| j.parent_from_joint.translation.vector)
        .collect();
    if ends.is_empty() {
        let farthest = l
            .collisions
            .iter()
            .map(|c| c.link_from_shape.translation.vector)
            .max_by(|a, b| a.norm().total_cmp(&b.norm()));
        ends.extend(farthest.or(Some(2.0 * l.com_in_link_m)));
    }
    ends.retain(|e| e.norm() > 1e-6);
    let total_m: f64 = ends.iter().map(|e| e.norm()).sum();
    let (r_min, r_max) = SKELETON_RADIUS_RANGE_M;
    let radius_m = if total_m > 0.0 {
        (l.mass_kg / (std::f64::consts::PI * SKELETON_DENSITY_KG_PER_M3 * total_m))
            .sqrt()
            .clamp(r_min, r_max)
    } else {
        r_max
    };
    let mut shapes: Vec<ShapeVisual> = l
        .collisions
        .iter()
        .map(|c| ShapeVisual {
            shape: primitive(&c.geometry),
            link_from_shape: c.link_from_shape,
            color_rgba,
        })
        .collect();
    // a joint ball at the origin
    shapes.push(ShapeVisual {
        shape: LinkShape::Sphere {
            radius_m: 1.2 * radius_m,
        },
        link_from_shape: Isometry3::identity(),
        color_rgba,
    });
    for end in ends {
        let length_m = end.norm();
        // the capsule's z axis along the bone, centred on its middle
        let rotation = UnitQuaternion::rotation_between(&Vector3::z(), &end).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        shapes.push(ShapeVisual {
            shape: LinkShape::Capsule { radius_m, length_m },
            link_from_shape: Isometry3::from_parts(Translation3::from(0.5 * end), rotation),
            color_rgba,
        });
    }
    shapes
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_robot_is_drawn_from_its_visuals_every_link_with_a_shape() {
        let model = robot::magnecko::model().merged();
        let (links, notes) = link_visuals(&model);
        assert!(notes.is_empty(), "{notes:?}");
        assert_eq!(links.len(), model.links.len());
        for link in &links {
            assert!(!link.shapes.is_empty(), "link {} drawn empty", link.name);
        }
        // the legs reach the feet: each shank ends in its foot sphere
        for leg in robot::magnecko::LEGS {
            let shank = links
                .iter()
                .find(|l| l.name == format!("{leg}_shank"))
                .unwrap();
            assert!(
                shank
                    .shapes
                    .iter()
                    .any(|s| matches!(s.shape, LinkShape::Capsule { .. }))
            );
            assert!(
                shank
                    .shapes
                    .iter()
                    .any(|s| matches!(s.shape, LinkShape::Sphere { .. }))
            );
        }
    }

    #[test]
    fn a_skeleton_bone_reaches_each_child_joint() {
        let mut model = robot::magnecko::model().merged();
        for link in &mut model.links {
            link.visuals.clear();
        }
        let (links, _) = link_visuals(&model);
        let base = &links[0];
        let bones: Vec<_> = base
            .shapes
            .iter()
            .filter_map(|s| match s.shape {
                LinkShape::Capsule { length_m, .. } => Some((s.link_from_shape, length_m)),
                _ => None,
            })
            .collect();
        // four hips at the body corners
        assert_eq!(bones.len(), 4);
        for (pose, length_m) in bones {
            let far_end = pose * Point3::new(0.0, 0.0, 0.5 * length_m);
            let [hx, hy] = robot::magnecko::HIP_OFFSET_M;
            assert!((far_end.x.abs() - hx).abs() < 1e-9 && (far_end.y.abs() - hy).abs() < 1e-9);
            assert!(far_end.z.abs() < 1e-9);
        }
    }
}
