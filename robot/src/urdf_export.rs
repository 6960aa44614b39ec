//! Writing a [`RobotModel`] as URDF: the model as the twin holds it (after the
//! loader's repairs, meshes as their collision proxies), so that another
//! simulator (MuJoCo, Isaac Sim, Drake) can load exactly the robot the twin
//! simulates — the built-in robot included, which has no URDF of its own.
//!
//! What is written: every link's `<inertial>` (mass, centre of mass, the full
//! inertia tensor about the centre of mass in link axes), its collision
//! primitives (box, cylinder, sphere) and visual primitives, and every joint
//! (type, parent, child, origin, axis, limits). Numbers are written in Rust's
//! shortest round-trip form, so that reading the file back gives the same
//! `f64`s; rotations as URDF `rpy` (R = R_z(yaw) R_y(pitch) R_x(roll), the
//! reader's convention), which round-trips to about 1e-16.
//!
//! What URDF cannot hold and is left out, each named in a comment at the top
//! of the file: named frames (e.g. the rope attachment), which links are
//! removable, the declared feet, and visual meshes (written as comments with
//! their file names, since the exported file need not sit beside them).

use crate::model::{Geometry, JointKind, RobotModel, VisualGeometry};
use nalgebra::Isometry3;
use std::fmt::Write;

/// `x y z` of a vector, shortest round-trip.
fn v3(v: &[f64]) -> String {
    format!("{:?} {:?} {:?}", v[0], v[1], v[2])
}

/// `<origin xyz=… rpy=…/>` of a pose.
fn origin(pose: &Isometry3<f64>) -> String {
    let (r, p, y) = pose.rotation.euler_angles();
    format!(
        r#"<origin xyz="{}" rpy="{}"/>"#,
        v3(pose.translation.vector.as_slice()),
        v3(&[r, p, y])
    )
}

/// `<geometry>…</geometry>` of a collision primitive.
fn geometry(g: &Geometry) -> String {
    match g {
        Geometry::Box { size_m } => format!(r#"<geometry><box size="{}"/></geometry>"#, v3(size_m)),
        Geometry::Cylinder { radius_m, length_m } => format!(
            r#"<geometry><cylinder radius="{radius_m:?}" length="{length_m:?}"/></geometry>"#
        ),
        Geometry::Sphere { radius_m } => {
            format!(r#"<geometry><sphere radius="{radius_m:?}"/></geometry>"#)
        }
    }
}

/// The model as URDF text (see the module documentation for what is kept).
pub fn to_urdf(model: &RobotModel) -> String {
    let mut s = String::new();
    let _ = writeln!(s, r#"<?xml version="1.0"?>"#);
    let _ = writeln!(
        s,
        "<!-- Written by offload-twin from its model of `{}`: inertials, collision and visual primitives, joints. -->",
        model.name
    );
    if !model.frames.is_empty() {
        let names: Vec<&str> = model.frames.iter().map(|f| f.name.as_str()).collect();
        let _ = writeln!(
            s,
            "<!-- Frames not written (URDF has none): {} -->",
            names.join(", ")
        );
    }
    let removable: Vec<&str> = model
        .links
        .iter()
        .filter(|l| l.removable)
        .map(|l| l.name.as_str())
        .collect();
    if !removable.is_empty() {
        let _ = writeln!(s, "<!-- Removable links: {} -->", removable.join(", "));
    }
    if !model.feet.is_empty() {
        let _ = writeln!(s, "<!-- Declared feet: {} -->", model.feet.join(", "));
    }
    let _ = writeln!(s, r#"<robot name="{}">"#, xml_escape(&model.name));
    for link in &model.links {
        let _ = writeln!(s, r#"  <link name="{}">"#, xml_escape(&link.name));
        let i = &link.inertia_kgm2;
        let _ = writeln!(
            s,
            r#"    <inertial><origin xyz="{}" rpy="0 0 0"/><mass value="{:?}"/><inertia ixx="{:?}" ixy="{:?}" ixz="{:?}" iyy="{:?}" iyz="{:?}" izz="{:?}"/></inertial>"#,
            v3(link.com_in_link_m.as_slice()),
            link.mass_kg,
            i[(0, 0)],
            i[(0, 1)],
            i[(0, 2)],
            i[(1, 1)],
            i[(1, 2)],
            i[(2, 2)]
        );
        for c in &link.collisions {
            let _ = writeln!(
                s,
                "    <collision>{}{}</collision>",
                origin(&c.link_from_shape),
                geometry(&c.geometry)
            );
        }
        for v in &link.visuals {
            let g = match &v.geometry {
                VisualGeometry::Primitive(g) => geometry(g),
                // URDF has no capsule: its enclosing cylinder (drawing only)
                VisualGeometry::Capsule { radius_m, length_m } => geometry(&Geometry::Cylinder {
                    radius_m: *radius_m,
                    length_m: length_m + 2.0 * radius_m,
                }),
                VisualGeometry::Mesh { filename, .. } => {
                    let _ = writeln!(
                        s,
                        "    <!-- visual mesh not written: {} -->",
                        xml_escape(filename)
                    );
                    continue;
                }
            };
            let material = v
                .color_rgba
                .map(|c| {
                    format!(
                        r#"<material name=""><color rgba="{:?} {:?} {:?} {:?}"/></material>"#,
                        c[0], c[1], c[2], c[3]
                    )
                })
                .unwrap_or_default();
            let _ = writeln!(
                s,
                "    <visual>{}{g}{material}</visual>",
                origin(&v.link_from_visual)
            );
        }
        let _ = writeln!(s, "  </link>");
    }
    for j in &model.joints {
        let _ = writeln!(
            s,
            r#"  <joint name="{}" type="{}">"#,
            xml_escape(&j.name),
            j.kind.as_str()
        );
        let _ = writeln!(
            s,
            r#"    <parent link="{}"/><child link="{}"/>{}"#,
            xml_escape(&model.links[j.parent].name),
            xml_escape(&model.links[j.child].name),
            origin(&j.parent_from_joint)
        );
        if j.kind != JointKind::Fixed {
            let _ = writeln!(s, r#"    <axis xyz="{}"/>"#, v3(j.axis.as_slice()));
            let mut attrs = String::new();
            if let Some(lo) = j.limits.lower {
                let _ = write!(attrs, r#" lower="{lo:?}""#);
            }
            if let Some(hi) = j.limits.upper {
                let _ = write!(attrs, r#" upper="{hi:?}""#);
            }
            if j.limits.effort.is_finite() {
                let _ = write!(attrs, r#" effort="{:?}""#, j.limits.effort);
            }
            if j.limits.velocity.is_finite() {
                let _ = write!(attrs, r#" velocity="{:?}""#, j.limits.velocity);
            }
            if !attrs.is_empty() {
                let _ = writeln!(s, "    <limit{attrs}/>");
            }
        }
        let _ = writeln!(s, "  </joint>");
    }
    let _ = writeln!(s, "</robot>");
    s
}

/// Escape the five XML special characters of an attribute value or comment.
fn xml_escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
        .replace("--", "&#45;&#45;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::magnecko;
    use crate::urdf::parse_urdf;

    /// The built-in robot written and read back is the same model: masses,
    /// centres of mass and inertias to 1e-12, joint frames and axes to 1e-12,
    /// the same joints in the same order, no repair.
    #[test]
    fn built_in_robot_round_trips() {
        let model = magnecko::model();
        let text = to_urdf(&model);
        let loaded = parse_urdf(&text, None).expect("the exported URDF parses");
        assert!(
            loaded.warnings.is_empty(),
            "reading the export repaired: {:?}",
            loaded.warnings
        );
        let back = loaded.model;
        assert_eq!(back.links.len(), model.links.len());
        for (a, b) in model.links.iter().zip(&back.links) {
            assert_eq!(a.name, b.name);
            assert!(
                (a.mass_kg - b.mass_kg).abs() <= 1e-12 * a.mass_kg,
                "{}",
                a.name
            );
            assert!(
                (a.com_in_link_m - b.com_in_link_m).norm() <= 1e-12,
                "{}",
                a.name
            );
            assert!(
                (a.inertia_kgm2 - b.inertia_kgm2).norm() <= 1e-12,
                "{}",
                a.name
            );
            assert_eq!(a.collisions.len(), b.collisions.len(), "{}", a.name);
        }
        assert_eq!(back.joints.len(), model.joints.len());
        for (a, b) in model.joints.iter().zip(&back.joints) {
            assert_eq!(
                (&a.name, a.kind, a.parent, a.child),
                (&b.name, b.kind, b.parent, b.child)
            );
            let d = a.parent_from_joint.inverse() * b.parent_from_joint;
            assert!(d.translation.vector.norm() <= 1e-12, "{}", a.name);
            assert!(d.rotation.angle() <= 1e-12, "{}", a.name);
            assert!((a.axis.into_inner() - b.axis.into_inner()).norm() <= 1e-12);
            assert_eq!(a.limits.lower, b.limits.lower);
            assert_eq!(a.limits.upper, b.limits.upper);
        }
        // at the same joint positions (a URDF has no default pose: it loads at zero)
        let (ma, mb) = (
            model.mass_properties_at(&model.default_q).unwrap(),
            back.mass_properties_at(&model.default_q).unwrap(),
        );
        assert!((ma.total_mass_kg - mb.total_mass_kg).abs() <= 1e-12);
        assert!((ma.com_in_base_m - mb.com_in_base_m).norm() <= 1e-12);
    }

    #[test]
    fn names_are_escaped() {
        assert_eq!(
            xml_escape(r#"a<b>&"c"'--"#),
            "a&lt;b&gt;&amp;&quot;c&quot;&apos;&#45;&#45;"
        );
    }
}
