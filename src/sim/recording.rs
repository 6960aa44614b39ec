//! Feeding a run to the rerun recorder ([`crate::record`]): the robot's
//! collision shapes once, then per control step the link poses, the rope, the
//! gantry and the power and velocity series.

use nalgebra::{Point3, Vector3};

use super::coupled::{CoupledSim, StepRecord};
use super::{RecordTarget, SimError};
use crate::record::{
    EventLevel, GantryVisual, LinkShape, LinkVisual, Recorder, RopeFrame, ShapeVisual, StepFrame,
};
use robot::model::Geometry;

/// Application id written into recordings.
pub const APPLICATION_ID: &str = "offload_twin";

/// Half footprint of the gantry drawn in the recording, m (*assumption*: a
/// 1 m × 1 m frame; the gantry's size does not enter the physics).
const GANTRY_HALF_FOOTPRINT_M: [f64; 2] = [0.5, 0.5];

/// A recorder and its reusable frame.
pub(crate) struct SimRecorder {
    recorder: Recorder,
    frame: StepFrame,
    required_offload_n: f64,
}

impl SimRecorder {
    /// Open the recording `target` asks for (none: `Ok(None)`) and log the
    /// robot's and the gantry's geometry.
    pub(crate) fn open(
        target: &RecordTarget,
        _scenario_name: &str,
        sim: &CoupledSim,
    ) -> Result<Option<SimRecorder>, SimError> {
        let mut recorder = match target {
            RecordTarget::None => return Ok(None),
            RecordTarget::File { path, prefix } => Recorder::create(path, APPLICATION_ID, prefix)?,
            RecordTarget::Stream { stream, prefix } => {
                Recorder::with_stream(stream.clone(), prefix)?
            }
        };
        recorder.log_robot_geometry(&link_visuals(sim))?;
        if let Some(rig) = sim.rig() {
            recorder.log_gantry_geometry(&GantryVisual {
                half_footprint_m: GANTRY_HALF_FOOTPRINT_M,
                height_m: rig.rig.guide_exit_world_m().z + 0.1,
            })?;
        }
        Ok(Some(SimRecorder {
            recorder,
            frame: StepFrame::default(),
            required_offload_n: sim.required_offload_n(),
        }))
    }

    /// Log one control step.
    pub(crate) fn log_step(&mut self, sim: &CoupledSim, r: &StepRecord) -> Result<(), SimError> {
        let frame = &mut self.frame;
        frame.clear();
        frame
            .link_poses
            .extend(sim.world().world_from_links().into_iter().enumerate());
        if let Some(s) = &r.rig {
            let o = &s.output;
            frame.rope = Some(RopeFrame {
                guide_exit_world_m: Point3::from(o.guide_exit_world_m),
                attachment_world_m: Point3::from(s.attachment_world_m),
                tension_n: o.tension_robot_side_n,
                error_force_world_n: o.force_on_robot_world_n
                    - Vector3::new(0.0, 0.0, self.required_offload_n),
                spring_extension_m: o.spring_extension_m,
            });
            frame.gantry_position_m = Some(o.gantry_position_m.into());
        }
        // total and winding only when the motors are configured
        if let Some(total) = r.power_w() {
            frame.scalars.push(("power/total_w", total));
        }
        frame.scalars.push(("power/joint_w", r.joint_power_w));
        if let Some(winding) = r.winding_power_w {
            frame.scalars.push(("power/winding_w", winding));
        }
        frame.scalars.extend([
            ("velocity/commanded_x_mps", r.command[0]),
            ("velocity/actual_x_mps", r.actual[0]),
            ("velocity/commanded_y_mps", r.command[1]),
            ("velocity/actual_y_mps", r.actual[1]),
            ("velocity/commanded_yaw_radps", r.command[2]),
            ("velocity/actual_yaw_radps", r.actual[2]),
        ]);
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

/// The robot's links as drawn: their collision shapes, the base grey, the
/// legs blue, the feet dark.
fn link_visuals(sim: &CoupledSim) -> Vec<LinkVisual> {
    let model = sim.world().model();
    model
        .links
        .iter()
        .enumerate()
        .map(|(i, link)| LinkVisual {
            name: link.name.clone(),
            shapes: link
                .collisions
                .iter()
                .map(|c| ShapeVisual {
                    shape: match c.geometry {
                        Geometry::Box { size_m } => LinkShape::Box {
                            half_extents_m: Vector3::from(size_m) * 0.5,
                        },
                        Geometry::Sphere { radius_m } => LinkShape::Sphere { radius_m },
                        Geometry::Cylinder { radius_m, length_m } => {
                            LinkShape::Cylinder { radius_m, length_m }
                        }
                    },
                    link_from_shape: c.link_from_shape,
                    color_rgba: if i == 0 {
                        [170, 170, 180, 255]
                    } else if matches!(c.geometry, Geometry::Sphere { .. }) {
                        [60, 60, 70, 255]
                    } else {
                        [70, 120, 200, 255]
                    },
                })
                .collect(),
        })
        .collect()
}
