//! Public robot descriptions load, repaired where needed, and simulate finitely:
//! the test fetches the `example-robot-data` wheel from PyPI with pip (URDFs only,
//! its meshes are never committed here) into `target/test-robots`, once, and loads
//! Solo-12 and ANYmal (or Go1). Meshes that the wheel does not ship become proxies
//! with a warning. Without pip the test fails with a message saying so.

use nalgebra::Isometry3;
use robot::urdf::{Warning, load_urdf_file};
use robot::{RobotWorld, WorldParams};
use std::path::{Path, PathBuf};
use std::process::Command;

fn cache_dir() -> PathBuf {
    // CARGO_TARGET_TMPDIR = <target>/tmp; keep the download beside it, shared by runs
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("..")
        .join("test-robots")
}

fn ensure_package() -> PathBuf {
    let dir = cache_dir();
    let marker = dir.join(".complete");
    if !marker.exists() {
        let out = Command::new("python3")
            .args(["-m", "pip", "install", "--no-deps", "--quiet", "--target"])
            .arg(&dir)
            .arg("example-robot-data")
            .output();
        match out {
            Ok(o) if o.status.success() => {}
            Ok(o) => panic!(
                "`python3 -m pip install --no-deps --target {} example-robot-data` failed; this test needs pip and PyPI access:\n{}",
                dir.display(),
                String::from_utf8_lossy(&o.stderr)
            ),
            Err(e) => panic!("this test needs python3 with pip to fetch example-robot-data: {e}"),
        }
        std::fs::write(&marker, b"ok").expect("cannot write the cache marker");
    }
    dir
}

fn find(dir: &Path, wanted: &[&str], out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            find(&p, wanted, out);
        } else if let Some(name) = p.file_name().and_then(|n| n.to_str()) {
            if wanted.contains(&name) {
                out.push(p);
            }
        }
    }
}

fn load_and_simulate(path: &Path, min_joints: usize) {
    let l = load_urdf_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let m = &l.model;
    assert!(
        m.num_actuated() >= min_joints,
        "{}: {} joints",
        path.display(),
        m.num_actuated()
    );
    let mp = m.mass_properties();
    assert!(mp.total_mass_kg > 1.0 && mp.com_in_base_m.iter().all(|c| c.is_finite()));
    for w in &l.warnings {
        if let Warning::MeshProxy { link, .. } = w {
            assert!(w.to_string().contains(link.as_str()));
        }
    }
    let mut w = RobotWorld::new(
        m,
        WorldParams::default(),
        Isometry3::translation(0.0, 0.0, 0.8),
        &m.default_q,
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    for _ in 0..100 {
        w.step()
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
    assert!(w.joint_positions().iter().all(|q| q.is_finite()));
}

#[test]
fn solo12_and_anymal_or_go1_load_and_simulate() {
    let dir = ensure_package();
    let mut found = Vec::new();
    find(&dir, &["solo12.urdf"], &mut found);
    assert!(
        !found.is_empty(),
        "solo12.urdf not found under {}",
        dir.display()
    );
    load_and_simulate(&found[0], 12);
    let mut others = Vec::new();
    find(&dir, &["anymal.urdf", "go1.urdf"], &mut others);
    assert!(
        !others.is_empty(),
        "neither anymal.urdf nor go1.urdf found under {}",
        dir.display()
    );
    load_and_simulate(&others[0], 12);
}
