//! Engine-independent robot description: links with inertials and collision
//! shapes, joints, named frames, kinematics and mass properties.
//!
//! Conventions follow URDF: a joint's child-link frame coincides with the joint
//! frame, placed at `parent_from_joint` in the parent link frame; the joint moves
//! the child about (revolute) or along (prismatic) `axis_in_joint`.
//! Joints are stored in depth-first order from the base, so a joint's parent
//! link is always placed before its child; the *actuated* (non-fixed) joints,
//! in that order, define the joint order of every `q`/`qdot`/torque vector.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, Unit, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Errors building or modifying a [`RobotModel`].
#[derive(Debug, Error, PartialEq)]
pub enum ModelError {
    /// A link or frame name was not found.
    #[error("no link named `{0}` in the robot model")]
    UnknownLink(String),
    /// The base link cannot be removed.
    #[error("link `{0}` is the base link and cannot be removed")]
    CannotRemoveBase(String),
    /// A mass or offset was out of range.
    #[error("{name} = {value} is out of range (allowed: {allowed})")]
    OutOfRange {
        /// Parameter name.
        name: String,
        /// Offending value.
        value: f64,
        /// The allowed range, in words.
        allowed: String,
    },
    /// The joint graph is not a tree rooted at one base link.
    #[error("the joints do not form a tree rooted at one base link: {0}")]
    NotATree(String),
    /// A `q` vector had the wrong length.
    #[error("joint vector has {got} entries, the model has {expected} actuated joints")]
    JointCount {
        /// Actuated joints in the model.
        expected: usize,
        /// Entries given.
        got: usize,
    },
}

/// A collision primitive (meshes are replaced by a proxy when loaded, see `urdf`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Geometry {
    /// Box with full edge lengths along the shape frame's x, y, z (m).
    Box {
        /// Full edge lengths (m).
        size_m: [f64; 3],
    },
    /// Cylinder along the shape frame's z axis (URDF convention).
    Cylinder {
        /// Radius (m).
        radius_m: f64,
        /// Full length along z (m).
        length_m: f64,
    },
    /// Sphere.
    Sphere {
        /// Radius (m).
        radius_m: f64,
    },
}

/// A collision shape placed in its link frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CollisionShape {
    /// Pose of the shape frame in the link frame.
    pub link_from_shape: Isometry3<f64>,
    /// The primitive.
    pub geometry: Geometry,
}

/// What a visual shape is: a collision primitive, a capsule, or a mesh file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum VisualGeometry {
    /// A box, cylinder or sphere, as in [`Geometry`].
    Primitive(Geometry),
    /// A capsule along the visual frame's z axis, centred.
    Capsule {
        /// Radius of the cylinder and of the end caps (m).
        radius_m: f64,
        /// Distance between the centres of the end caps (m).
        length_m: f64,
    },
    /// A mesh file (URDF `<mesh>`).
    Mesh {
        /// The file name as written in the URDF.
        filename: String,
        /// The file it resolves to, if it was found.
        path: Option<std::path::PathBuf>,
        /// Scale along x, y, z (URDF `scale`, default 1).
        scale: [f64; 3],
    },
}

/// A visual shape placed in its link frame (URDF `<visual>`): for drawing
/// only, the dynamics never read it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Visual {
    /// Pose of the visual frame in the link frame.
    pub link_from_visual: Isometry3<f64>,
    /// The shape.
    pub geometry: VisualGeometry,
    /// Colour red, green, blue, alpha in [0, 1] (URDF material), if given.
    pub color_rgba: Option<[f64; 4]>,
}

/// A rigid link with its inertial and collision shapes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Link {
    /// Unique name.
    pub name: String,
    /// Mass (kg), > 0 after loading.
    pub mass_kg: f64,
    /// Centre of mass in the link frame (m).
    pub com_in_link_m: Vector3<f64>,
    /// Inertia tensor about the CoM, in link-frame axes (kg m²), symmetric positive definite.
    pub inertia_kgm2: Matrix3<f64>,
    /// Collision shapes.
    pub collisions: Vec<CollisionShape>,
    /// Visual shapes (drawing only; may be empty).
    #[serde(default)]
    pub visuals: Vec<Visual>,
    /// Whether this link is a removable part (e.g. a battery).
    pub removable: bool,
}

/// The kind of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointKind {
    /// Rotation about the axis, within limits.
    Revolute,
    /// Rotation about the axis, unlimited.
    Continuous,
    /// Translation along the axis, within limits.
    Prismatic,
    /// Rigid connection (merged away before simulation).
    Fixed,
}

impl JointKind {
    /// The URDF spelling.
    pub fn as_str(self) -> &'static str {
        match self {
            JointKind::Revolute => "revolute",
            JointKind::Continuous => "continuous",
            JointKind::Prismatic => "prismatic",
            JointKind::Fixed => "fixed",
        }
    }
}

/// Joint limits. Position limits are `None` for continuous joints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct JointLimits {
    /// Lower position limit (rad or m), `None` if unlimited.
    pub lower: Option<f64>,
    /// Upper position limit (rad or m), `None` if unlimited.
    pub upper: Option<f64>,
    /// Effort limit (N m or N), > 0; `f64::INFINITY` if not given.
    pub effort: f64,
    /// Velocity limit (rad/s or m/s), > 0; `f64::INFINITY` if not given.
    pub velocity: f64,
}

/// What a robot's own description says of one joint's drive, beyond its
/// limits: armature, joint friction, PD gains and the motor behind it. Each
/// `None` means "not given here": the world then uses the actuator's value
/// for every joint (`ActuatorParams`, zero unless a robot supplies one), the
/// power meter reports no winding loss without a motor. Filled from a URDF's
/// `<dynamics damping friction>` and from a scenario's actuator groups
/// (`[[robot.actuators]]`, docs/robot-models.md).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct JointActuation {
    /// Reflected rotor inertia on the joint coordinate, kg m² (≥ 0).
    pub armature_kgm2: Option<f64>,
    /// Coulomb friction τ_c, N m (≥ 0); URDF `<dynamics friction>`.
    pub coulomb_friction_nm: Option<f64>,
    /// Viscous friction b, N m s/rad (≥ 0); URDF `<dynamics damping>`.
    pub viscous_friction_nms_per_rad: Option<f64>,
    /// PD stiffness k_p, N m/rad (≥ 0): used when the command gives no
    /// per-joint gain.
    pub kp_nm_per_rad: Option<f64>,
    /// PD damping k_d, N m s/rad (≥ 0): used when the command gives no
    /// per-joint gain.
    pub kd_nms_per_rad: Option<f64>,
    /// The motor behind the joint's gearbox, for the power meter's winding
    /// loss; `None`: not configured.
    pub motor: Option<crate::power::MotorParams>,
}

/// A joint between a parent and a child link.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Joint {
    /// Unique name.
    pub name: String,
    /// The kind.
    pub kind: JointKind,
    /// Parent link index.
    pub parent: usize,
    /// Child link index.
    pub child: usize,
    /// Joint (= child link) frame in the parent link frame at q = 0.
    pub parent_from_joint: Isometry3<f64>,
    /// Unit axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Limits.
    pub limits: JointLimits,
    /// Armature, friction, gains and motor as the robot's description gives
    /// them (default: none given).
    #[serde(default)]
    pub actuation: JointActuation,
}

impl Joint {
    /// Child-from-joint motion at coordinate `q` (rad or m): `joint_from_child`.
    pub fn motion(&self, q: f64) -> Isometry3<f64> {
        match self.kind {
            JointKind::Revolute | JointKind::Continuous => Isometry3::from_parts(
                Translation3::identity(),
                UnitQuaternion::from_axis_angle(&self.axis, q),
            ),
            JointKind::Prismatic => Isometry3::from_parts(
                Translation3::from(self.axis.into_inner() * q),
                UnitQuaternion::identity(),
            ),
            JointKind::Fixed => Isometry3::identity(),
        }
    }

    /// Whether the joint has a degree of freedom.
    pub fn is_actuated(&self) -> bool {
        self.kind != JointKind::Fixed
    }
}

/// A named frame attached to a link (e.g. `rope_attachment`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Frame {
    /// Unique name.
    pub name: String,
    /// Link index.
    pub link: usize,
    /// Frame pose in the link frame.
    pub link_from_frame: Isometry3<f64>,
}

/// Mass properties at a given pose.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MassProperties {
    /// Total mass (kg).
    pub total_mass_kg: f64,
    /// Centre of mass in the base frame (m).
    pub com_in_base_m: Vector3<f64>,
    /// (link name, mass in kg) for each link, in model order.
    pub link_masses_kg: Vec<(String, f64)>,
}

/// An engine-independent robot description. Link 0 is the base.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotModel {
    /// Robot name.
    pub name: String,
    /// Links; index 0 is the base.
    pub links: Vec<Link>,
    /// Joints in depth-first order from the base.
    pub joints: Vec<Joint>,
    /// Named frames.
    pub frames: Vec<Frame>,
    /// Default joint positions, one per actuated joint (rad or m).
    pub default_q: Vec<f64>,
    /// The links (or frames of merged links) that are the robot's feet: the
    /// bodies whose floor contacts the gait metrics and contact outputs
    /// report. Empty (the default): every leaf link.
    #[serde(default)]
    pub feet: Vec<String>,
}

/// Inertia of a point mass `m` at offset `r` from a reference point: m (|r|² I − r rᵀ).
pub fn point_mass_inertia(mass_kg: f64, r_m: &Vector3<f64>) -> Matrix3<f64> {
    mass_kg * (Matrix3::identity() * r_m.norm_squared() - r_m * r_m.transpose())
}

impl RobotModel {
    /// Build a model: checks that the joints form a tree rooted at `links[0]`,
    /// sorts the joints depth-first (keeping the given order among siblings)
    /// and fills `default_q` with zeros clamped into the limits if its length is wrong.
    pub fn new(
        name: impl Into<String>,
        links: Vec<Link>,
        joints: Vec<Joint>,
        frames: Vec<Frame>,
        default_q: Vec<f64>,
    ) -> Result<Self, ModelError> {
        let n = links.len();
        if n == 0 {
            return Err(ModelError::NotATree("no links".into()));
        }
        let mut parent_of = vec![None; n];
        for j in &joints {
            if j.parent >= n || j.child >= n {
                return Err(ModelError::NotATree(format!(
                    "joint `{}` refers to a missing link",
                    j.name
                )));
            }
            if j.child == 0 {
                return Err(ModelError::NotATree(format!(
                    "joint `{}` has the base as child",
                    j.name
                )));
            }
            if parent_of[j.child].is_some() {
                return Err(ModelError::NotATree(format!(
                    "link `{}` has more than one parent joint",
                    links[j.child].name
                )));
            }
            parent_of[j.child] = Some(j.parent);
        }
        let mut sorted = Vec::with_capacity(joints.len());
        let mut visited = vec![false; n];
        // Depth-first, siblings in the given order; with an explicit stack
        // and child lists, so that a long chain neither overflows the call
        // stack nor costs time quadratic in its length.
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, j) in joints.iter().enumerate() {
            children[j.parent].push(i);
        }
        let mut stack: Vec<(usize, usize)> = vec![(0, 0)];
        visited[0] = true;
        while let Some(&mut (l, ref mut next)) = stack.last_mut() {
            match children[l].get(*next) {
                Some(&i) => {
                    *next += 1;
                    let child = joints[i].child;
                    if !visited[child] {
                        visited[child] = true;
                        sorted.push(i);
                        stack.push((child, 0));
                    }
                }
                None => {
                    stack.pop();
                }
            }
        }
        if let Some(l) = visited.iter().position(|v| !v) {
            return Err(ModelError::NotATree(format!(
                "link `{}` is not connected to the base `{}`",
                links[l].name, links[0].name
            )));
        }
        let joints: Vec<Joint> = sorted.into_iter().map(|i| joints[i].clone()).collect();
        let mut model = Self {
            name: name.into(),
            links,
            joints,
            frames,
            default_q,
            feet: Vec::new(),
        };
        if model.default_q.len() != model.num_actuated() {
            model.default_q = model
                .actuated_joints()
                .map(|j| {
                    0.0_f64.clamp(
                        j.limits.lower.unwrap_or(f64::MIN),
                        j.limits.upper.unwrap_or(f64::MAX),
                    )
                })
                .collect();
        }
        Ok(model)
    }

    /// The actuated (non-fixed) joints, in model joint order.
    pub fn actuated_joints(&self) -> impl Iterator<Item = &Joint> {
        self.joints.iter().filter(|j| j.is_actuated())
    }

    /// Number of actuated joints.
    pub fn num_actuated(&self) -> usize {
        self.actuated_joints().count()
    }

    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// A frame by name.
    pub fn frame(&self, name: &str) -> Option<&Frame> {
        self.frames.iter().find(|f| f.name == name)
    }

    /// The joint whose child is `link`, if any.
    pub fn parent_joint(&self, link: usize) -> Option<&Joint> {
        self.joints.iter().find(|j| j.child == link)
    }

    /// Poses of all links in the base frame (`base_from_link`) at joint positions `q`
    /// (actuated order).
    pub fn link_poses(&self, q: &[f64]) -> Result<Vec<Isometry3<f64>>, ModelError> {
        if q.len() != self.num_actuated() {
            return Err(ModelError::JointCount {
                expected: self.num_actuated(),
                got: q.len(),
            });
        }
        let mut poses = vec![Isometry3::identity(); self.links.len()];
        let mut qi = 0;
        for j in &self.joints {
            let qj = if j.is_actuated() {
                qi += 1;
                q[qi - 1]
            } else {
                0.0
            };
            poses[j.child] = poses[j.parent] * j.parent_from_joint * j.motion(qj);
        }
        Ok(poses)
    }

    /// Links in the subtree below (and including) `link`.
    pub fn subtree(&self, link: usize) -> Vec<usize> {
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); self.links.len()];
        for j in &self.joints {
            if j.parent < children.len() {
                children[j.parent].push(j.child);
            }
        }
        let mut out = vec![link];
        let mut i = 0;
        while i < out.len() {
            let l = out[i];
            if let Some(c) = children.get(l) {
                out.extend_from_slice(c);
            }
            i += 1;
        }
        out
    }

    /// The feet as link indices: the declared [`RobotModel::feet`] (a name of
    /// a link merged into its parent counts as that parent), else the leaf
    /// links. Unknown names are skipped; [`RobotModel::set_feet`] refuses them.
    pub fn foot_links(&self) -> Vec<usize> {
        if self.feet.is_empty() {
            return self.leaf_links();
        }
        let mut out = Vec::new();
        for name in &self.feet {
            let link = self
                .link_index(name)
                .or_else(|| self.frame(name).map(|f| f.link));
            if let Some(l) = link
                && !out.contains(&l)
            {
                out.push(l);
            }
        }
        out
    }

    /// Declare the feet by link (or merged-link frame) name.
    pub fn set_feet(&mut self, names: &[String]) -> Result<(), ModelError> {
        for name in names {
            if self.link_index(name).is_none() && self.frame(name).is_none() {
                return Err(ModelError::UnknownLink(name.clone()));
            }
        }
        self.feet = names.to_vec();
        Ok(())
    }

    /// Leaf links (no child joint) other than the base.
    pub fn leaf_links(&self) -> Vec<usize> {
        let mut has_child = vec![false; self.links.len()];
        for j in &self.joints {
            if let Some(h) = has_child.get_mut(j.parent) {
                *h = true;
            }
        }
        (1..self.links.len()).filter(|&l| !has_child[l]).collect()
    }

    /// Mass properties at joint positions `q` (actuated order); CoM in the base frame.
    pub fn mass_properties_at(&self, q: &[f64]) -> Result<MassProperties, ModelError> {
        let poses = self.link_poses(q)?;
        let total: f64 = self.links.iter().map(|l| l.mass_kg).sum();
        let mut moment = Vector3::zeros();
        for (l, p) in self.links.iter().zip(&poses) {
            moment += l.mass_kg * (p * Point3::from(l.com_in_link_m)).coords;
        }
        Ok(MassProperties {
            total_mass_kg: total,
            com_in_base_m: if total > 0.0 {
                moment / total
            } else {
                Vector3::zeros()
            },
            link_masses_kg: self
                .links
                .iter()
                .map(|l| (l.name.clone(), l.mass_kg))
                .collect(),
        })
    }

    /// Mass properties at the default pose.
    pub fn mass_properties(&self) -> MassProperties {
        // default_q always has the right length (ensured by `new`)
        self.mass_properties_at(&self.default_q)
            .unwrap_or(MassProperties {
                total_mass_kg: 0.0,
                com_in_base_m: Vector3::zeros(),
                link_masses_kg: Vec::new(),
            })
    }

    /// Remove a link and everything below it (e.g. the battery). Frames on removed
    /// links are removed too; `default_q` loses the entries of removed joints.
    pub fn remove_link(&mut self, name: &str) -> Result<(), ModelError> {
        let l = self
            .link_index(name)
            .ok_or_else(|| ModelError::UnknownLink(name.into()))?;
        if l == 0 {
            return Err(ModelError::CannotRemoveBase(name.into()));
        }
        let removed = self.subtree(l);
        let keep: Vec<bool> = (0..self.links.len())
            .map(|i| !removed.contains(&i))
            .collect();
        let mut new_index = vec![usize::MAX; self.links.len()];
        let mut k = 0;
        for (i, &kp) in keep.iter().enumerate() {
            if kp {
                new_index[i] = k;
                k += 1;
            }
        }
        let mut new_q = Vec::new();
        let mut qi = 0;
        for j in &self.joints {
            if j.is_actuated() {
                if keep[j.child] {
                    new_q.push(self.default_q[qi]);
                }
                qi += 1;
            }
        }
        self.joints.retain(|j| keep[j.child]);
        for j in &mut self.joints {
            j.parent = new_index[j.parent];
            j.child = new_index[j.child];
        }
        self.frames.retain(|f| keep[f.link]);
        for f in &mut self.frames {
            f.link = new_index[f.link];
        }
        let mut i = 0;
        self.links.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        self.default_q = new_q;
        Ok(())
    }

    /// Add a point mass `mass_kg` at `offset_m` in the frame of `link` (ballast, or
    /// the simulation-side added mass of the paper's lunar compensation). Updates the
    /// link's mass, CoM and inertia (parallel-axis theorem).
    pub fn add_point_mass(
        &mut self,
        link: &str,
        offset_m: Vector3<f64>,
        mass_kg: f64,
    ) -> Result<(), ModelError> {
        if !(mass_kg.is_finite() && mass_kg > 0.0) {
            return Err(ModelError::OutOfRange {
                name: "mass_kg".into(),
                value: mass_kg,
                allowed: "finite and > 0".into(),
            });
        }
        if !offset_m.iter().all(|v| v.is_finite()) {
            return Err(ModelError::OutOfRange {
                name: "offset_m".into(),
                value: f64::NAN,
                allowed: "finite".into(),
            });
        }
        let l = self
            .link_index(link)
            .ok_or_else(|| ModelError::UnknownLink(link.into()))?;
        let lk = &mut self.links[l];
        let m0 = lk.mass_kg;
        let m = m0 + mass_kg;
        let com = (lk.com_in_link_m * m0 + offset_m * mass_kg) / m;
        lk.inertia_kgm2 = lk.inertia_kgm2
            + point_mass_inertia(m0, &(lk.com_in_link_m - com))
            + point_mass_inertia(mass_kg, &(offset_m - com));
        lk.mass_kg = m;
        lk.com_in_link_m = com;
        Ok(())
    }

    /// A copy with every fixed joint merged: the child's mass, inertia, collision
    /// shapes, frames and child joints move to the parent; the merged link's name
    /// becomes a frame of the parent. Actuated joint order is preserved.
    pub fn merged(&self) -> RobotModel {
        // One pass over the joints in model (depth-first) order, as the
        // one-joint-at-a-time merge would go, but without its quadratic
        // renumbering: `target[l]` is the link that `l` ends up in and
        // `target_from[l]` its pose there (None: `l` is its own target).
        let n = self.links.len();
        let mut target: Vec<usize> = (0..n).collect();
        let mut target_from: Vec<Option<Isometry3<f64>>> = vec![None; n];
        let mut links = self.links.clone();
        let mut frames = self.frames.clone();
        let mut merged_frames = Vec::new();
        // Frames on a link that is merged later move with it.
        let mut frames_on: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (i, f) in frames.iter().enumerate() {
            if f.link < n {
                frames_on[f.link].push(i);
            }
        }
        let mut joints = Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let parent = target[j.parent];
            let parent_from_joint = match target_from[j.parent] {
                Some(t) => t * j.parent_from_joint,
                None => j.parent_from_joint,
            };
            if j.kind != JointKind::Fixed {
                joints.push(Joint {
                    parent,
                    parent_from_joint,
                    ..j.clone()
                });
                continue;
            }
            let parent_from_child = parent_from_joint;
            let child = self.links[j.child].clone();
            // merge inertials
            let p = &mut links[parent];
            let c_child = (parent_from_child * Point3::from(child.com_in_link_m)).coords;
            let mass = p.mass_kg + child.mass_kg;
            if mass > 0.0 {
                let com = (p.com_in_link_m * p.mass_kg + c_child * child.mass_kg) / mass;
                let r = parent_from_child.rotation.to_rotation_matrix();
                let i_child = r.matrix() * child.inertia_kgm2 * r.matrix().transpose();
                p.inertia_kgm2 = p.inertia_kgm2
                    + point_mass_inertia(p.mass_kg, &(p.com_in_link_m - com))
                    + i_child
                    + point_mass_inertia(child.mass_kg, &(c_child - com));
                p.com_in_link_m = com;
                p.mass_kg = mass;
            }
            for s in &child.collisions {
                p.collisions.push(CollisionShape {
                    link_from_shape: parent_from_child * s.link_from_shape,
                    geometry: s.geometry.clone(),
                });
            }
            for v in &child.visuals {
                p.visuals.push(Visual {
                    link_from_visual: parent_from_child * v.link_from_visual,
                    ..v.clone()
                });
            }
            let child_i = j.child;
            for &fi in &frames_on[child_i] {
                let f = &mut frames[fi];
                f.link = parent;
                f.link_from_frame = parent_from_child * f.link_from_frame;
            }
            merged_frames.push(Frame {
                name: child.name.clone(),
                link: parent,
                link_from_frame: parent_from_child,
            });
            target[child_i] = parent;
            target_from[child_i] = Some(parent_from_child);
        }
        frames.extend(merged_frames);
        // Drop the merged links and renumber.
        let mut new_index = vec![usize::MAX; n];
        let mut kept = Vec::with_capacity(n);
        for (l, link) in links.into_iter().enumerate() {
            if target[l] == l {
                new_index[l] = kept.len();
                kept.push(link);
            }
        }
        for jj in &mut joints {
            jj.parent = new_index[jj.parent];
            jj.child = new_index[jj.child];
        }
        for f in &mut frames {
            f.link = new_index[target[f.link]];
        }
        RobotModel {
            name: self.name.clone(),
            links: kept,
            joints,
            frames,
            default_q: self.default_q.clone(),
            feet: self.feet.clone(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    fn link(name: &str, m: f64, com: Vector3<f64>) -> Link {
        Link {
            name: name.into(),
            mass_kg: m,
            com_in_link_m: com,
            inertia_kgm2: Matrix3::identity() * 0.01,
            collisions: vec![],
            visuals: vec![],
            removable: false,
        }
    }

    fn two_link(kind: JointKind) -> RobotModel {
        let j = Joint {
            name: "j".into(),
            kind,
            parent: 0,
            child: 1,
            parent_from_joint: Isometry3::translation(1.0, 0.0, 0.0),
            axis: Vector3::z_axis(),
            limits: JointLimits {
                lower: Some(-1.0),
                upper: Some(1.0),
                effort: 1.0,
                velocity: 1.0,
            },
            actuation: JointActuation::default(),
        };
        RobotModel::new(
            "t",
            vec![
                link("a", 1.0, Vector3::zeros()),
                link("b", 3.0, Vector3::x()),
            ],
            vec![j],
            vec![],
            vec![],
        )
        .unwrap()
    }

    #[test]
    fn merging_a_fixed_joint_preserves_mass_com_and_inertia_about_the_com() {
        let m = two_link(JointKind::Fixed);
        let before = m.mass_properties();
        let merged = m.merged();
        assert_eq!(merged.links.len(), 1);
        let after = merged.mass_properties();
        assert_relative_eq!(before.total_mass_kg, after.total_mass_kg);
        assert_relative_eq!(before.com_in_base_m, after.com_in_base_m, epsilon = 1e-12);
        // inertia about the combined com (x = 1.5): Izz = 0.02 + 1*1.5^2 + 3*0.5^2
        assert_relative_eq!(
            merged.links[0].inertia_kgm2[(2, 2)],
            0.02 + 2.25 + 0.75,
            epsilon = 1e-12
        );
        assert!(merged.frame("b").is_some());
    }

    #[test]
    fn point_mass_and_removal_change_mass_and_com_as_expected() {
        let mut m = two_link(JointKind::Revolute);
        m.add_point_mass("a", Vector3::new(0.0, 2.0, 0.0), 4.0)
            .unwrap();
        let mp = m.mass_properties();
        assert_relative_eq!(mp.total_mass_kg, 8.0);
        assert_relative_eq!(
            mp.com_in_base_m,
            Vector3::new(6.0 / 8.0, 8.0 / 8.0, 0.0),
            epsilon = 1e-12
        );
        m.remove_link("b").unwrap();
        assert_eq!(m.num_actuated(), 0);
        assert_relative_eq!(m.mass_properties().total_mass_kg, 5.0);
        assert!(m.remove_link("a").is_err());
        assert!(m.add_point_mass("a", Vector3::zeros(), -1.0).is_err());
    }

    #[test]
    fn link_poses_rotate_about_the_axis() {
        let m = two_link(JointKind::Revolute);
        let p = m.link_poses(&[std::f64::consts::FRAC_PI_2]).unwrap();
        let c = p[1] * Point3::from(m.links[1].com_in_link_m);
        assert_relative_eq!(c.coords, Vector3::new(1.0, 1.0, 0.0), epsilon = 1e-12);
        assert!(m.link_poses(&[]).is_err());
    }
}
