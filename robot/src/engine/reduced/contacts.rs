//! Floor contact candidates of the reduced engine: every collision shape's
//! lowest points against the floor z = 0, the warm-start keys, and the floor's
//! force on each body as the solve leaves it.

use super::ReducedArticulation;
use crate::contact::ContactParams;
use crate::model::{CollisionShape, Geometry};
use nalgebra::{Isometry3, Point3, Vector3};

/// A contact candidate: a point of a collision shape, in the shape's frame, or the
/// lowest point of a sphere or cylinder rim (found per step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum ShapePoints {
    /// Box corners.
    Box { half_m: Vector3<f64> },
    /// Sphere: its lowest point.
    Sphere { radius_m: f64 },
    /// Cylinder along the shape's z: the lowest point of each end rim.
    Cylinder { radius_m: f64, half_length_m: f64 },
}

impl ShapePoints {
    /// The candidate points of a collision shape, with its pose in the link.
    pub(super) fn of(shape: &CollisionShape) -> (Isometry3<f64>, ShapePoints) {
        let p = match shape.geometry {
            Geometry::Box { size_m } => ShapePoints::Box {
                half_m: Vector3::from(size_m) * 0.5,
            },
            Geometry::Sphere { radius_m } => ShapePoints::Sphere { radius_m },
            Geometry::Cylinder { radius_m, length_m } => ShapePoints::Cylinder {
                radius_m,
                half_length_m: 0.5 * length_m,
            },
        };
        (shape.link_from_shape, p)
    }
}

/// A contact key for warm starting: body, shape, point.
pub(super) type ContactKey = (usize, usize, usize);

/// One contact point in the current step's problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Contact {
    pub(super) key: ContactKey,
    pub(super) body: usize,
    pub(super) point_world_m: Vector3<f64>,
}

/// The floor's force on one body in the last step, world frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyContact {
    /// Force (N): the step's contact impulses / dt.
    pub force_world_n: Vector3<f64>,
    /// Sum of the normal impulses (N s) (0: no contact).
    pub normal_impulse_ns: f64,
    /// Normal-impulse-weighted contact point (m).
    pub point_world_m: Vector3<f64>,
}

/// Target velocity of a normal (or limit) row: a penetration `depth` (m or
/// rad; < 0 is a gap) beyond `slop` is removed at `erp` per step, at most at
/// `max_correction_mps` (Baumgarte); a gap may close in this step, not more.
pub(super) fn row_target(params: &ContactParams, depth: f64, slop: f64, dt_s: f64) -> f64 {
    if depth > slop {
        (params.erp * (depth - slop) / dt_s).min(params.max_correction_mps)
    } else if depth < 0.0 {
        depth / dt_s
    } else {
        0.0
    }
}

impl ReducedArticulation {
    /// Contact candidates of every shape against the floor z = 0.
    pub(super) fn collect_contacts(&mut self, dt_s: f64) {
        self.contacts.clear();
        if !self.floor {
            return;
        }
        let margin = self.contact.margin_m;
        for l in 0..self.bodies.len() {
            let pose = self.world_from_link[l];
            let (w, v_origin) = self.link_twist[l];
            let origin = pose.translation.vector;
            for (si, (link_from_shape, shape)) in self.bodies[l].shapes.iter().enumerate() {
                let world_from_shape = pose * link_from_shape;
                let mut push = |pi: usize, x: Vector3<f64>| {
                    // the point's height after this step at its present velocity
                    // (only a descent counts)
                    let vz = v_origin.z + w.cross(&(x - origin)).z;
                    if x.z + dt_s * vz.min(0.0) < margin {
                        self.contacts.push(Contact {
                            key: (l, si, pi),
                            body: l,
                            point_world_m: x,
                        });
                    }
                };
                match *shape {
                    ShapePoints::Sphere { radius_m } => {
                        let c = world_from_shape.translation.vector;
                        push(0, c - Vector3::z() * radius_m);
                    }
                    ShapePoints::Box { half_m } => {
                        for (pi, s) in [
                            (-1.0, -1.0, -1.0),
                            (1.0, -1.0, -1.0),
                            (-1.0, 1.0, -1.0),
                            (1.0, 1.0, -1.0),
                            (-1.0, -1.0, 1.0),
                            (1.0, -1.0, 1.0),
                            (-1.0, 1.0, 1.0),
                            (1.0, 1.0, 1.0),
                        ]
                        .into_iter()
                        .enumerate()
                        {
                            let local = Point3::new(s.0 * half_m.x, s.1 * half_m.y, s.2 * half_m.z);
                            push(pi, (world_from_shape * local).coords);
                        }
                    }
                    ShapePoints::Cylinder {
                        radius_m,
                        half_length_m,
                    } => {
                        let axis = world_from_shape.rotation * Vector3::z();
                        // the rim's lowest point: away from the axis, most downward
                        let down = -Vector3::z() + axis * axis.z;
                        let radial = if down.norm() > 1e-9 {
                            down.normalize() * radius_m
                        } else {
                            Vector3::zeros()
                        };
                        let c = world_from_shape.translation.vector;
                        for (pi, s) in [-1.0, 1.0].into_iter().enumerate() {
                            let cap = c + axis * (s * half_length_m);
                            if radial.norm() > 0.0 {
                                push(pi, cap + radial);
                            } else {
                                // axis vertical: four rim points
                                let (t1, t2) = (Vector3::x() * radius_m, Vector3::y() * radius_m);
                                for (qi, r) in [t1, -t1, t2, -t2].into_iter().enumerate() {
                                    push(2 + 4 * pi + qi, cap + r);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}
