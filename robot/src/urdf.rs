//! URDF loading into a [`RobotModel`], with the repairs that real URDFs need.
//!
//! Parsed with `roxmltree` so that every defect can be seen and reported (urdf-rs
//! silently defaults a missing inertial to zero). Each defect gives a
//! [`Warning`] naming the link and the repair, or a typed [`UrdfError`]:
//!
//! | defect | repair |
//! | --- | --- |
//! | missing `<inertial>` on a link attached by a fixed joint | massless; merged into its parent |
//! | missing `<inertial>` or zero mass on a moving link or the base | [`MIN_LINK_MASS_KG`] at the link origin, sphere inertia of radius [`MIN_LINK_RADIUS_M`] |
//! | negative or non-finite mass | error [`UrdfError::InvalidMass`] |
//! | inertia not symmetric positive definite (or violating the triangle inequality) | eigenvalues raised to at least [`INERTIA_FLOOR_FRACTION`] of the largest (and [`MIN_LINK_INERTIA_KGM2`]) and to satisfy the triangle inequality, eigenvectors kept |
//! | mesh collision (found or not) | box with the link's equivalent inertia at the CoM, in the principal axes; a sphere of [`MIN_LINK_RADIUS_M`] if the inertia is degenerate |
//! | `floating` / `planar` joints, cycles, unknown links | error |
//! | `<visual>` with missing or unknown geometry | skipped with a warning; the others become [`Visual`]s (drawing only; meshes resolved like collision meshes, `path: None` when not found) |

use crate::model::{
    CollisionShape, Frame, Geometry, Joint, JointActuation, JointKind, JointLimits, Link,
    ModelError, RobotModel, Visual, VisualGeometry,
};
use nalgebra::{Isometry3, Matrix3, SymmetricEigen, Translation3, Unit, UnitQuaternion, Vector3};
use std::fmt;
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Mass given to a moving link with zero or missing mass (kg). Small against any
/// real link (≥ 0.05 kg in the robots tested) yet keeps the solver well posed.
pub const MIN_LINK_MASS_KG: f64 = 1e-2;
/// Radius of the sphere whose inertia a repaired link gets, and of degenerate proxies (m).
pub const MIN_LINK_RADIUS_M: f64 = 0.02;
/// Smallest principal inertia after repair (kg m²).
pub const MIN_LINK_INERTIA_KGM2: f64 = 1e-7;
/// Smallest principal inertia after repair, as a fraction of the largest.
pub const INERTIA_FLOOR_FRACTION: f64 = 1e-3;

/// Errors that make a URDF unusable.
#[derive(Debug, Error)]
pub enum UrdfError {
    /// The file could not be read.
    #[error("cannot read URDF `{path}`: {source}")]
    Io {
        /// File path.
        path: PathBuf,
        /// Cause.
        source: std::io::Error,
    },
    /// Not well-formed XML or not a `<robot>`.
    #[error("URDF is not valid XML: {0}")]
    Xml(String),
    /// A required element or attribute is missing.
    #[error("{element}: missing {what}")]
    Missing {
        /// Where.
        element: String,
        /// What is missing.
        what: String,
    },
    /// A number parsed but lies outside its allowed range.
    #[error("{element}: attribute `{attribute}` = {value} is out of range; allowed {allowed}")]
    OutOfRange {
        /// Where.
        element: String,
        /// Attribute name.
        attribute: String,
        /// The value.
        value: f64,
        /// The allowed range, with its unit.
        allowed: &'static str,
    },
    /// A number could not be parsed.
    #[error(
        "{element}: attribute `{attribute}` = `{value}` is not a list of {expected} finite numbers"
    )]
    BadNumber {
        /// Where.
        element: String,
        /// Attribute name.
        attribute: String,
        /// Raw text.
        value: String,
        /// How many numbers were expected.
        expected: usize,
    },
    /// A joint names a link that does not exist.
    #[error("joint `{joint}` refers to unknown link `{link}`")]
    UnknownLink {
        /// Joint name.
        joint: String,
        /// Link name.
        link: String,
    },
    /// A link mass is negative or not finite.
    #[error("link `{link}`: mass = {value} kg is invalid (allowed: finite and >= 0)")]
    InvalidMass {
        /// Link name.
        link: String,
        /// The mass.
        value: f64,
    },
    /// A joint type we do not support.
    #[error(
        "joint `{joint}`: type `{kind}` is not supported (allowed: revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJoint {
        /// Joint name.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// The link/joint graph is not a tree.
    #[error(transparent)]
    Model(#[from] ModelError),
}

/// A defect found and repaired while loading.
#[derive(Debug, Clone, PartialEq)]
pub enum Warning {
    /// `<inertial>` missing.
    MissingInertial {
        /// Link name.
        link: String,
        /// Whether it was treated as massless (fixed child) rather than given [`MIN_LINK_MASS_KG`].
        massless: bool,
    },
    /// Mass zero.
    ZeroMass {
        /// Link name.
        link: String,
        /// As in [`Warning::MissingInertial`].
        massless: bool,
    },
    /// Inertia not positive definite.
    InertiaRepaired {
        /// Link name.
        link: String,
        /// Eigenvalues before (kg m²).
        before_kgm2: [f64; 3],
        /// Eigenvalues after (kg m²).
        after_kgm2: [f64; 3],
    },
    /// A mesh was replaced by a primitive proxy.
    MeshProxy {
        /// Link name.
        link: String,
        /// The mesh file name as written.
        filename: String,
        /// Whether the file was found.
        found: bool,
        /// The proxy used.
        proxy: Geometry,
    },
    /// An element we ignore (e.g. an unknown geometry).
    Ignored {
        /// Link or joint name.
        element: String,
        /// What was ignored.
        what: String,
    },
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let repair = |massless: bool| {
            if massless {
                "treated as massless and merged into its parent".to_string()
            } else {
                format!(
                    "given {MIN_LINK_MASS_KG} kg with the inertia of a {MIN_LINK_RADIUS_M} m sphere"
                )
            }
        };
        match self {
            Warning::MissingInertial { link, massless } => {
                write!(f, "link `{link}`: no <inertial>; {}", repair(*massless))
            }
            Warning::ZeroMass { link, massless } => {
                write!(f, "link `{link}`: zero mass; {}", repair(*massless))
            }
            Warning::InertiaRepaired {
                link,
                before_kgm2,
                after_kgm2,
            } => write!(
                f,
                "link `{link}`: inertia not positive definite (eigenvalues {before_kgm2:?} kg m²); eigenvalues raised to {after_kgm2:?} kg m²"
            ),
            Warning::MeshProxy {
                link,
                filename,
                found,
                proxy,
            } => write!(
                f,
                "link `{link}`: mesh `{filename}` {}; collision replaced by proxy {proxy:?}",
                if *found {
                    "not loaded (meshes are not simulated)"
                } else {
                    "not found"
                }
            ),
            Warning::Ignored { element, what } => write!(f, "{element}: ignored {what}"),
        }
    }
}

/// A loaded URDF: the model and the repairs applied.
#[derive(Debug, Clone)]
pub struct LoadedUrdf {
    /// The model (fixed joints not yet merged; see [`RobotModel::merged`]).
    pub model: RobotModel,
    /// Repairs applied, in document order.
    pub warnings: Vec<Warning>,
}

/// Load a URDF file; meshes are resolved relative to the file (and `package://`
/// against the file's ancestor directories).
pub fn load_urdf_file(path: &Path) -> Result<LoadedUrdf, UrdfError> {
    let text = std::fs::read_to_string(path).map_err(|source| UrdfError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse_urdf(&text, path.parent())
}

fn nums<const N: usize>(
    node: roxmltree::Node,
    attr: &str,
    element: &str,
) -> Result<Option<[f64; N]>, UrdfError> {
    let Some(raw) = node.attribute(attr) else {
        return Ok(None);
    };
    let bad = || UrdfError::BadNumber {
        element: element.to_string(),
        attribute: attr.to_string(),
        value: raw.to_string(),
        expected: N,
    };
    let v: Vec<f64> = raw
        .split_whitespace()
        .map(|s| s.parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| bad())?;
    if v.len() != N || v.iter().any(|x| !x.is_finite()) {
        return Err(bad());
    }
    let mut out = [0.0; N];
    out.copy_from_slice(&v);
    Ok(Some(out))
}

fn num(node: roxmltree::Node, attr: &str, element: &str) -> Result<Option<f64>, UrdfError> {
    Ok(nums::<1>(node, attr, element)?.map(|v| v[0]))
}

fn child<'a, 'i>(node: roxmltree::Node<'a, 'i>, name: &str) -> Option<roxmltree::Node<'a, 'i>> {
    node.children().find(|c| c.has_tag_name(name))
}

fn origin(node: roxmltree::Node, element: &str) -> Result<Isometry3<f64>, UrdfError> {
    let Some(o) = child(node, "origin") else {
        return Ok(Isometry3::identity());
    };
    let xyz = nums::<3>(o, "xyz", element)?.unwrap_or([0.0; 3]);
    let rpy = nums::<3>(o, "rpy", element)?.unwrap_or([0.0; 3]);
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]),
    ))
}

/// Make an inertia tensor symmetric positive definite and physically valid
/// (triangle inequality), returning the eigenvalues before/after if it changed.
pub fn repair_inertia(i: &Matrix3<f64>) -> (Matrix3<f64>, Option<([f64; 3], [f64; 3])>) {
    let sym = (i + i.transpose()) * 0.5;
    let eig = SymmetricEigen::new(sym);
    let ev = eig.eigenvalues;
    let max = ev.max().max(MIN_LINK_INERTIA_KGM2);
    let floor = (max * INERTIA_FLOOR_FRACTION).max(MIN_LINK_INERTIA_KGM2);
    let mut new = [ev[0].max(floor), ev[1].max(floor), ev[2].max(floor)];
    for k in 0..3 {
        let others = new[(k + 1) % 3] + new[(k + 2) % 3];
        if new[k] > others {
            // raise the two others equally until the inequality holds
            let d = 0.5 * (new[k] - others) * (1.0 + 1e-9);
            new[(k + 1) % 3] += d;
            new[(k + 2) % 3] += d;
        }
    }
    let changed =
        (0..3).any(|k| (new[k] - ev[k]).abs() > 1e-12 * max) || (sym - i).norm() > 1e-12 * max;
    let out = eig.eigenvectors
        * Matrix3::from_diagonal(&Vector3::from(new))
        * eig.eigenvectors.transpose();
    if changed {
        (out, Some(([ev[0], ev[1], ev[2]], new)))
    } else {
        (sym, None)
    }
}

/// The box whose inertia about its centre equals `inertia` for `mass_kg`,
/// placed at `com` in the principal axes; a sphere of [`MIN_LINK_RADIUS_M`] if degenerate.
pub fn equivalent_inertia_proxy(
    mass_kg: f64,
    com: &Vector3<f64>,
    inertia: &Matrix3<f64>,
) -> CollisionShape {
    let eig = SymmetricEigen::new((inertia + inertia.transpose()) * 0.5);
    let ev = eig.eigenvalues;
    let side = |a: f64, b: f64, c: f64| (6.0 * (b + c - a) / mass_kg).max(0.0).sqrt();
    let dims = [
        side(ev[0], ev[1], ev[2]),
        side(ev[1], ev[2], ev[0]),
        side(ev[2], ev[0], ev[1]),
    ];
    let mut rot = eig.eigenvectors;
    if rot.determinant() < 0.0 {
        rot.column_mut(2).neg_mut();
    }
    let ok = mass_kg > 0.0 && dims.iter().all(|d| d.is_finite() && *d > 1e-3);
    let r = nalgebra::Rotation3::from_matrix_unchecked(rot);
    CollisionShape {
        link_from_shape: Isometry3::from_parts(
            Translation3::from(*com),
            UnitQuaternion::from_rotation_matrix(&r),
        ),
        geometry: if ok {
            Geometry::Box { size_m: dims }
        } else {
            Geometry::Sphere {
                radius_m: MIN_LINK_RADIUS_M,
            }
        },
    }
}

fn resolve_mesh(filename: &str, base: Option<&Path>) -> bool {
    mesh_path(filename, base).is_some()
}

/// The file a URDF mesh `filename` names: `package://PKG/REL` looked up in
/// `base` and the folders above it (as `PKG/REL`, or `REL` in a folder named
/// `PKG`), `file://ABS`, or a path relative to `base`.
pub fn mesh_path(filename: &str, base: Option<&Path>) -> Option<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let mut parts = rest.splitn(2, '/');
        let pkg = parts.next().unwrap_or("");
        let rel = parts.next().unwrap_or("");
        let mut dir = base.map(Path::to_path_buf);
        while let Some(d) = dir {
            let candidate = d.join(pkg).join(rel);
            if candidate.is_file() {
                return Some(candidate);
            }
            if d.file_name().is_some_and(|n| n == pkg) && d.join(rel).is_file() {
                return Some(d.join(rel));
            }
            dir = d.parent().map(Path::to_path_buf);
        }
        None
    } else if let Some(abs) = filename.strip_prefix("file://") {
        Some(PathBuf::from(abs)).filter(|p| p.is_file())
    } else {
        Some(
            base.map(|b| b.join(filename))
                .unwrap_or_else(|| PathBuf::from(filename)),
        )
        .filter(|p| p.is_file())
    }
}

/// The `<visual>` elements of link `l`: primitives, meshes (resolved against
/// `base_dir`) and their material colours (inline, or by name from the
/// top-level `<material>`s in `materials`). Visuals with missing dimensions
/// are skipped with a warning.
fn parse_visuals(
    l: roxmltree::Node,
    el: &str,
    base_dir: Option<&Path>,
    materials: &[(String, [f64; 4])],
    warnings: &mut Vec<Warning>,
) -> Result<Vec<Visual>, UrdfError> {
    let mut visuals = Vec::new();
    for v in l.children().filter(|c| c.has_tag_name("visual")) {
        let link_from_visual = origin(v, el)?;
        let Some(g) = child(v, "geometry").and_then(|g| g.children().find(|n| n.is_element()))
        else {
            continue;
        };
        let geometry = match g.tag_name().name() {
            "box" => nums::<3>(g, "size", el)?
                .map(|s| VisualGeometry::Primitive(Geometry::Box { size_m: s })),
            "sphere" => num(g, "radius", el)?
                .map(|r| VisualGeometry::Primitive(Geometry::Sphere { radius_m: r })),
            "cylinder" => match (num(g, "radius", el)?, num(g, "length", el)?) {
                (Some(r), Some(len)) => Some(VisualGeometry::Primitive(Geometry::Cylinder {
                    radius_m: r,
                    length_m: len,
                })),
                _ => None,
            },
            "mesh" => {
                let filename = g.attribute("filename").unwrap_or("").to_string();
                let scale = nums::<3>(g, "scale", el)?.unwrap_or([1.0; 3]);
                Some(VisualGeometry::Mesh {
                    path: mesh_path(&filename, base_dir),
                    filename,
                    scale,
                })
            }
            _ => None,
        };
        let ok = match &geometry {
            Some(VisualGeometry::Primitive(p)) => geometry_ok(p),
            Some(_) => true,
            None => false,
        };
        let Some(geometry) = geometry.filter(|_| ok) else {
            warnings.push(Warning::Ignored {
                element: el.to_owned(),
                what: "a visual with missing, unknown or non-positive geometry".into(),
            });
            continue;
        };
        let color_rgba = match child(v, "material") {
            Some(m) => match child(m, "color") {
                Some(c) => nums::<4>(c, "rgba", el)?,
                None => m
                    .attribute("name")
                    .and_then(|n| materials.iter().find(|(name, _)| name == n))
                    .map(|(_, rgba)| *rgba),
            },
            None => None,
        };
        visuals.push(Visual {
            link_from_visual,
            geometry,
            color_rgba,
        });
    }
    Ok(visuals)
}

/// Parse URDF text; `base_dir` resolves mesh paths (None: meshes count as not found).
pub fn parse_urdf(text: &str, base_dir: Option<&Path>) -> Result<LoadedUrdf, UrdfError> {
    let doc = roxmltree::Document::parse(text).map_err(|e| UrdfError::Xml(e.to_string()))?;
    let robot = doc.root_element();
    if !robot.has_tag_name("robot") {
        return Err(UrdfError::Xml(format!(
            "root element is <{}>, expected <robot>",
            robot.tag_name().name()
        )));
    }
    let robot_name = robot.attribute("name").unwrap_or("robot").to_string();
    let mut warnings = Vec::new();

    // joints first (to know which links are fixed children)
    struct RawJoint {
        name: String,
        kind: JointKind,
        parent: String,
        child: String,
        origin: Isometry3<f64>,
        axis: Vector3<f64>,
        limits: JointLimits,
        actuation: JointActuation,
    }
    let mut raw_joints = Vec::new();
    for j in robot.children().filter(|c| c.has_tag_name("joint")) {
        let name = j.attribute("name").ok_or(UrdfError::Missing {
            element: "<joint>".into(),
            what: "name".into(),
        })?;
        let el = format!("joint `{name}`");
        let ty = j.attribute("type").ok_or(UrdfError::Missing {
            element: el.clone(),
            what: "type".into(),
        })?;
        let kind = match ty {
            "revolute" => JointKind::Revolute,
            "continuous" => JointKind::Continuous,
            "prismatic" => JointKind::Prismatic,
            "fixed" => JointKind::Fixed,
            other => {
                return Err(UrdfError::UnsupportedJoint {
                    joint: name.into(),
                    kind: other.into(),
                });
            }
        };
        let link_attr = |tag: &str| -> Result<String, UrdfError> {
            child(j, tag)
                .and_then(|n| n.attribute("link"))
                .map(str::to_string)
                .ok_or(UrdfError::Missing {
                    element: el.clone(),
                    what: format!("<{tag} link=…>"),
                })
        };
        let axis = match child(j, "axis") {
            Some(a) => nums::<3>(a, "xyz", &el)?.unwrap_or([1.0, 0.0, 0.0]),
            None => [1.0, 0.0, 0.0],
        };
        let axis = Vector3::from(axis);
        if kind != JointKind::Fixed && axis.norm() < 1e-9 {
            return Err(UrdfError::BadNumber {
                element: el,
                attribute: "axis xyz".into(),
                value: format!("{axis:?}"),
                expected: 3,
            });
        }
        let mut limits = JointLimits {
            lower: None,
            upper: None,
            effort: f64::INFINITY,
            velocity: f64::INFINITY,
        };
        if let Some(l) = child(j, "limit") {
            if matches!(kind, JointKind::Revolute | JointKind::Prismatic) {
                limits.lower = Some(num(l, "lower", &el)?.unwrap_or(0.0));
                limits.upper = Some(num(l, "upper", &el)?.unwrap_or(0.0));
            }
            if let Some(e) = num(l, "effort", &el)?.filter(|e| *e > 0.0) {
                limits.effort = e;
            }
            if let Some(v) = num(l, "velocity", &el)?.filter(|v| *v > 0.0) {
                limits.velocity = v;
            }
        }
        if let (Some(lo), Some(hi)) = (limits.lower, limits.upper) {
            if lo > hi {
                return Err(UrdfError::BadNumber {
                    element: el,
                    attribute: "limit lower/upper".into(),
                    value: format!("{lo} > {hi}"),
                    expected: 2,
                });
            }
        }
        // <dynamics damping friction>: viscous and Coulomb joint friction; a
        // moving joint without it has none (zero, never another robot's)
        let mut actuation = JointActuation::default();
        if kind != JointKind::Fixed {
            let dynamics = child(j, "dynamics");
            let read = |attr: &str| -> Result<f64, UrdfError> {
                let v = match dynamics {
                    Some(d) => num(d, attr, &el)?.unwrap_or(0.0),
                    None => 0.0,
                };
                if v.is_finite() && v >= 0.0 {
                    Ok(v)
                } else {
                    Err(UrdfError::OutOfRange {
                        element: el.clone(),
                        attribute: format!("dynamics {attr}"),
                        value: v,
                        allowed: if attr == "damping" {
                            "[0, ∞) N m s/rad"
                        } else {
                            "[0, ∞) N m"
                        },
                    })
                }
            };
            actuation.viscous_friction_nms_per_rad = Some(read("damping")?);
            actuation.coulomb_friction_nm = Some(read("friction")?);
            actuation.armature_kgm2 = Some(0.0);
        }
        raw_joints.push(RawJoint {
            name: name.into(),
            kind,
            parent: link_attr("parent")?,
            child: link_attr("child")?,
            origin: origin(j, &el)?,
            axis: if axis.norm() > 1e-9 {
                axis.normalize()
            } else {
                Vector3::x()
            },
            limits,
            actuation,
        });
    }

    // Name look-ups by hash, so that loading is linear in the file's size.
    let fixed_children: std::collections::HashSet<&str> = raw_joints
        .iter()
        .filter(|j| j.kind == JointKind::Fixed)
        .map(|j| j.child.as_str())
        .collect();
    // top-level materials, referred to by name from the visuals
    let mut materials = Vec::new();
    for m in robot.children().filter(|c| c.has_tag_name("material")) {
        if let (Some(name), Some(c)) = (m.attribute("name"), child(m, "color")) {
            if let Some(rgba) = nums::<4>(c, "rgba", "<material>")? {
                materials.push((name.to_owned(), rgba));
            }
        }
    }
    let mut links = Vec::new();
    for l in robot.children().filter(|c| c.has_tag_name("link")) {
        let name = l.attribute("name").ok_or(UrdfError::Missing {
            element: "<link>".into(),
            what: "name".into(),
        })?;
        let el = format!("link `{name}`");
        let fixed_child = fixed_children.contains(name);
        let mut mass = 0.0;
        let mut com = Vector3::zeros();
        let mut inertia = Matrix3::zeros();
        let repaired_mass = |warnings: &mut Vec<Warning>, missing: bool| {
            let w = if missing {
                Warning::MissingInertial {
                    link: name.into(),
                    massless: fixed_child,
                }
            } else {
                Warning::ZeroMass {
                    link: name.into(),
                    massless: fixed_child,
                }
            };
            warnings.push(w);
        };
        match child(l, "inertial") {
            None => repaired_mass(&mut warnings, true),
            Some(inl) => {
                let o = origin(inl, &el)?;
                mass = child(inl, "mass")
                    .map(|m| num(m, "value", &el))
                    .transpose()?
                    .flatten()
                    .unwrap_or(0.0);
                if mass < 0.0 {
                    return Err(UrdfError::InvalidMass {
                        link: name.into(),
                        value: mass,
                    });
                }
                com = o.translation.vector;
                if let Some(i) = child(inl, "inertia") {
                    let g = |a: &str| num(i, a, &el).map(|v| v.unwrap_or(0.0));
                    let (ixx, ixy, ixz, iyy, iyz, izz) = (
                        g("ixx")?,
                        g("ixy")?,
                        g("ixz")?,
                        g("iyy")?,
                        g("iyz")?,
                        g("izz")?,
                    );
                    let local = Matrix3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
                    let r = o.rotation.to_rotation_matrix();
                    inertia = r.matrix() * local * r.matrix().transpose();
                }
                if mass == 0.0 {
                    repaired_mass(&mut warnings, false);
                }
            }
        }
        if mass == 0.0 {
            if fixed_child {
                inertia = Matrix3::zeros();
            } else {
                mass = MIN_LINK_MASS_KG;
                inertia =
                    Matrix3::identity() * (0.4 * mass * MIN_LINK_RADIUS_M * MIN_LINK_RADIUS_M);
            }
        } else {
            let (fixed, change) = repair_inertia(&inertia);
            if let Some((before, after)) = change {
                warnings.push(Warning::InertiaRepaired {
                    link: name.into(),
                    before_kgm2: before,
                    after_kgm2: after,
                });
            }
            inertia = fixed;
        }
        let mut collisions = Vec::new();
        for c in l.children().filter(|c| c.has_tag_name("collision")) {
            let link_from_shape = origin(c, &el)?;
            let Some(g) = child(c, "geometry").and_then(|g| g.children().find(|n| n.is_element()))
            else {
                continue;
            };
            let geometry = match g.tag_name().name() {
                "box" => nums::<3>(g, "size", &el)?.map(|s| Geometry::Box { size_m: s }),
                "sphere" => num(g, "radius", &el)?.map(|r| Geometry::Sphere { radius_m: r }),
                "cylinder" => match (num(g, "radius", &el)?, num(g, "length", &el)?) {
                    (Some(r), Some(len)) => Some(Geometry::Cylinder {
                        radius_m: r,
                        length_m: len,
                    }),
                    _ => None,
                },
                "mesh" => {
                    let filename = g.attribute("filename").unwrap_or("").to_string();
                    let found = resolve_mesh(&filename, base_dir);
                    let proxy = equivalent_inertia_proxy(mass, &com, &inertia);
                    warnings.push(Warning::MeshProxy {
                        link: name.into(),
                        filename,
                        found,
                        proxy: proxy.geometry.clone(),
                    });
                    collisions.push(proxy);
                    continue;
                }
                other => {
                    warnings.push(Warning::Ignored {
                        element: el.clone(),
                        what: format!("collision geometry <{other}>"),
                    });
                    None
                }
            };
            match geometry {
                Some(geometry) if geometry_ok(&geometry) => collisions.push(CollisionShape {
                    link_from_shape,
                    geometry,
                }),
                _ => warnings.push(Warning::Ignored {
                    element: el.clone(),
                    what: "a collision shape with missing or non-positive dimensions".into(),
                }),
            }
        }
        let visuals = parse_visuals(l, &el, base_dir, &materials, &mut warnings)?;
        links.push(Link {
            name: name.into(),
            mass_kg: mass,
            com_in_link_m: com,
            inertia_kgm2: inertia,
            collisions,
            visuals,
            removable: false,
        });
    }
    if links.is_empty() {
        return Err(UrdfError::Missing {
            element: format!("robot `{robot_name}`"),
            what: "any <link>".into(),
        });
    }
    // root: the link that is nobody's child
    let children: std::collections::HashSet<&str> =
        raw_joints.iter().map(|j| j.child.as_str()).collect();
    let roots: Vec<usize> = (0..links.len())
        .filter(|&i| !children.contains(links[i].name.as_str()))
        .collect();
    if roots.len() != 1 {
        return Err(ModelError::NotATree(format!(
            "{} links have no parent joint (need exactly one root)",
            roots.len()
        ))
        .into());
    }
    links.swap(0, roots[0]);
    // The first link of each name, as a linear search would find it.
    let mut by_name: std::collections::HashMap<&str, usize> =
        std::collections::HashMap::with_capacity(links.len());
    for (i, l) in links.iter().enumerate() {
        by_name.entry(l.name.as_str()).or_insert(i);
    }
    let index = |joint: &str, name: &str| {
        by_name
            .get(name)
            .copied()
            .ok_or_else(|| UrdfError::UnknownLink {
                joint: joint.into(),
                link: name.into(),
            })
    };
    let mut joints = Vec::new();
    for j in &raw_joints {
        joints.push(Joint {
            name: j.name.clone(),
            kind: j.kind,
            parent: index(&j.name, &j.parent)?,
            child: index(&j.name, &j.child)?,
            parent_from_joint: j.origin,
            axis: Unit::new_normalize(j.axis),
            limits: j.limits,
            actuation: j.actuation,
        });
    }
    let frames: Vec<Frame> = Vec::new();
    let model = RobotModel::new(robot_name, links, joints, frames, Vec::new())?;
    // a massless base would make a floating articulation singular
    let mut model = model;
    if model.merged().links[0].mass_kg <= 0.0 {
        let name = model.links[0].name.clone();
        warnings.push(Warning::ZeroMass {
            link: name,
            massless: false,
        });
        let l = &mut model.links[0];
        l.mass_kg = MIN_LINK_MASS_KG;
        l.inertia_kgm2 =
            Matrix3::identity() * (0.4 * MIN_LINK_MASS_KG * MIN_LINK_RADIUS_M * MIN_LINK_RADIUS_M);
    }
    Ok(LoadedUrdf { model, warnings })
}

fn geometry_ok(g: &Geometry) -> bool {
    match g {
        Geometry::Box { size_m } => size_m.iter().all(|s| *s > 0.0),
        Geometry::Sphere { radius_m } => *radius_m > 0.0,
        Geometry::Cylinder { radius_m, length_m } => *radius_m > 0.0 && *length_m > 0.0,
    }
}
/// One line counting the loader's repairs by kind: "26 meshes replaced by boxes, 4 massless links merged".
pub fn repair_summary(repairs: &[String]) -> String {
    let count = |needle: &str| repairs.iter().filter(|r| r.contains(needle)).count();
    let meshes = count("collision replaced by proxy");
    let merged = count("merged into its parent");
    let other = repairs.len() - meshes - merged;
    let mut parts = Vec::new();
    if meshes > 0 {
        parts.push(format!(
            "{meshes} mesh collisions replaced by boxes of the link's inertia"
        ));
    }
    if merged > 0 {
        parts.push(format!("{merged} massless links merged into their parents"));
    }
    if other > 0 {
        parts.push(format!("{other} other repairs"));
    }
    format!("{} repairs: {}", repairs.len(), parts.join(", "))
}
