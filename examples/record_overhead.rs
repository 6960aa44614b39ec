//! Measures what `Recorder::log_step` costs per control step, for the issue's
//! budget: recording may add at most 15 % to a simulation that itself runs at
//! ≥ 150× real time. At the paper's 50 Hz control rate a control step then takes
//! at most 20 ms / 150 = 133 µs of wall time, so the recorder's share must stay
//! under about 20 µs per step.
//!
//! Run: `cargo run --example record_overhead [--release] [STEPS [FLUSH_EVERY_STEPS]]`.
//! It logs a Magnecko-sized frame every step (13 links, rope, gantry, 9 series
//! plus the 7 derived from the rope) and prints the time per step
//! in the calling thread and the CPU time of the whole process (rerun's batcher
//! and file-writer threads included) per step.

use std::time::Instant;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use offload_twin::record::{
    GantryVisual, Layout, LinkShape, LinkVisual, Recorder, RecorderParams, RopeFrame, ShapeVisual,
    StepFrame, series,
};

const DT_S: f64 = 0.02;
const LINKS: usize = 13;

const SERIES: [&str; 9] = [
    "power/total_w",
    "power/joint_w",
    "power/winding_w",
    "velocity/commanded_x_mps",
    "velocity/actual_x_mps",
    "velocity/commanded_y_mps",
    "velocity/actual_y_mps",
    "velocity/commanded_yaw_radps",
    "velocity/actual_yaw_radps",
];

/// CPU time of this process (all threads), seconds, from /proc/self/stat.
fn process_cpu_s() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    let after_name = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after_name.split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0) // USER_HZ is 100 on Linux
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let steps: usize = std::env::args()
        .nth(1)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(50_000);
    let path = std::env::temp_dir().join("offload-twin-record-overhead.rrd");
    let flush_every_steps: usize = std::env::args()
        .nth(2)
        .map(|s| s.parse())
        .transpose()?
        .unwrap_or(RecorderParams::default().flush_every_steps);
    let mut recorder = Recorder::create(&path, "offload_twin_bench", "rig", Layout::default())?
        .with_params(RecorderParams {
            flush_every_steps,
            ..RecorderParams::default()
        })?;
    let links: Vec<LinkVisual> = (0..LINKS)
        .map(|i| LinkVisual {
            name: format!("link_{i}"),
            shapes: vec![ShapeVisual {
                shape: LinkShape::Capsule {
                    radius_m: 0.02,
                    length_m: 0.2,
                },
                link_from_shape: Isometry3::identity(),
                color_rgba: [200, 200, 200, 255],
            }],
            meshes: vec![],
        })
        .collect();
    recorder.log_robot_geometry(&links)?;
    recorder.log_gantry_geometry(&GantryVisual {
        half_footprint_m: [0.6, 0.6],
        height_m: 2.3,
    })?;

    let mut frame = StepFrame::default();
    let fill = |frame: &mut StepFrame, i: usize| {
        let t_s = i as f64 * DT_S;
        frame.clear();
        for link in 0..LINKS {
            frame.link_poses.push((
                link,
                Isometry3::from_parts(
                    Translation3::new(0.4 * t_s, 0.01 * link as f64, 0.3),
                    UnitQuaternion::from_euler_angles(0.0, 0.0, 0.1 * t_s),
                ),
            ));
        }
        frame.rope = Some(RopeFrame {
            guide_exit_world_m: Point3::new(0.4 * t_s - 0.05, 0.0, 2.2),
            attachment_world_m: Point3::new(0.4 * t_s, 0.0, 0.3),
            tension_n: 117.2,
            error_force_world_n: Vector3::new(-3.0, 0.0, -0.05),
            spring_extension_m: 0.4,
        });
        frame.gantry_position_m = Some([0.4 * t_s - 0.05, 0.0]);
        for (k, name) in SERIES.iter().enumerate() {
            frame.scalars.push((name, t_s + k as f64));
        }
    };

    let cpu_start = process_cpu_s();
    let start = Instant::now();
    let mut fill_s = 0.0;
    for i in 0..steps {
        let fill_start = Instant::now();
        fill(&mut frame, i);
        fill_s += fill_start.elapsed().as_secs_f64();
        recorder.log_step(i as f64 * DT_S, &frame)?;
        if let Some(rope) = &frame.rope {
            recorder.log_scalars(i as f64 * DT_S, &series::rope_series(rope))?;
        }
    }
    let logged_s = start.elapsed().as_secs_f64() - fill_s;
    let finish_start = Instant::now();
    recorder.finish()?;
    let finish_s = finish_start.elapsed().as_secs_f64();
    let total_s = start.elapsed().as_secs_f64() - fill_s;
    let cpu_s = cpu_start.zip(process_cpu_s()).map(|(a, b)| b - a - fill_s);

    let per_step_us = |s: f64| 1e6 * s / steps as f64;
    println!(
        "steps: {steps} ({:.0} s of simulation at 50 Hz)",
        steps as f64 * DT_S
    );
    println!(
        "log_step, calling thread:        {:.2} µs/step",
        per_step_us(logged_s)
    );
    println!("finish (last flush + file close): {:.1} ms", 1e3 * finish_s);
    println!(
        "log_step + finish, wall:          {:.2} µs/step",
        per_step_us(total_s)
    );
    if let Some(cpu_s) = cpu_s {
        println!(
            "process CPU, all threads:         {:.2} µs/step",
            per_step_us(cpu_s)
        );
    }
    println!(
        "budget at 150x real time, 50 Hz: 15 % of 133 µs = 20 µs/step; file: {} ({} bytes)",
        path.display(),
        std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0)
    );
    Ok(())
}
