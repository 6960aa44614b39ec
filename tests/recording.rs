//! A recording written by `record::Recorder` can be read back: every entity of the
//! documented layout is in the file, the `sim_time` timeline spans exactly the
//! logged steps (none lost to batching, including the partial batch at the end
//! and the steps still buffered when a run stops early), every step of every
//! moving entity is there, meshes are embedded where rerun can draw them and
//! refused where it cannot, and the file carries a blueprint with the view
//! properties (camera, legends) rerun's Rust API cannot set.

use std::collections::{BTreeMap, BTreeSet};
use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use offload_twin::record::{
    Camera, EventLevel, GantryVisual, Layout, LinkShape, LinkVisual, MeshVisual, RecordError,
    Recorder, RecorderParams, RopeFrame, SIM_TIMELINE, ShapeVisual, StepFrame, open_stream, series,
};
use rerun::StoreKind;
use rerun::external::re_log_encoding::DecoderApp;
use rerun::log::{Chunk, LogMsg};

const DT_S: f64 = 0.02;
const STEPS: usize = 50;

/// What the file holds for one entity of the recording store.
#[derive(Debug, Default)]
struct EntitySummary {
    /// Component identifiers logged as static, e.g. `Boxes3D:half_sizes`.
    static_components: BTreeSet<String>,
    /// Component identifiers logged on a timeline.
    temporal_components: BTreeSet<String>,
    /// Rows on `sim_time`.
    sim_time_rows: usize,
    /// Earliest and latest `sim_time`, ns.
    sim_time_range_ns: Option<(i64, i64)>,
}

struct Contents {
    recording: BTreeMap<String, EntitySummary>,
    timelines: BTreeSet<String>,
    /// Entities of the last blueprint store in the file (the one the viewer
    /// applies).
    blueprint_entities: BTreeSet<String>,
    /// How many blueprint stores the file holds.
    blueprints: usize,
}

/// `offload-twin run SCENARIO --duration-s DURATION` into a fresh folder
/// named after `name`, which it returns; the run must succeed.
fn run_binary(name: &str, scenario: &str, duration_s: &str) -> PathBuf {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("recording-test-{name}"));
    let _ = std::fs::remove_dir_all(&out);
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_offload-twin"))
        .args(["run", scenario, "--duration-s", duration_s, "--out"])
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    assert!(status.status.success(), "{status:?}");
    out
}

fn out_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("recording-test-{name}.rrd"))
}

fn read_back(path: &Path) -> Contents {
    let file = std::fs::File::open(path).expect("recording file exists");
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an rrd file");
    let mut contents = Contents {
        recording: BTreeMap::new(),
        timelines: BTreeSet::new(),
        blueprint_entities: BTreeSet::new(),
        blueprints: 0,
    };
    let mut blueprint_id = None;
    for msg in decoder {
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg.expect("decodable message") else {
            continue;
        };
        let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("valid chunk");
        let entity = chunk.entity_path().to_string();
        if store_id.kind() == StoreKind::Blueprint {
            if blueprint_id.as_ref() != Some(&store_id) {
                blueprint_id = Some(store_id);
                contents.blueprint_entities.clear();
                contents.blueprints += 1;
            }
            contents.blueprint_entities.insert(entity);
            continue;
        }
        let summary = contents.recording.entry(entity).or_default();
        let components = chunk
            .components_identifiers()
            .map(|c| c.to_string())
            .filter(|c| !c.contains("Indicator"));
        if chunk.is_static() {
            summary.static_components.extend(components);
        } else {
            summary.temporal_components.extend(components);
        }
        for (name, column) in chunk.timelines() {
            contents.timelines.insert(name.to_string());
            if name.as_str() == SIM_TIMELINE {
                summary.sim_time_rows += column.num_rows();
                let range = column.time_range();
                let (lo, hi) = (range.min.as_i64(), range.max.as_i64());
                summary.sim_time_range_ns = Some(match summary.sim_time_range_ns {
                    None => (lo, hi),
                    Some((a, b)) => (a.min(lo), b.max(hi)),
                });
            }
        }
    }
    contents
}

fn robot_links() -> Vec<LinkVisual> {
    let grey = [120, 120, 130, 255];
    vec![
        LinkVisual {
            name: "base".into(),
            shapes: vec![ShapeVisual {
                shape: LinkShape::Box {
                    half_extents_m: Vector3::new(0.2, 0.15, 0.05),
                },
                link_from_shape: Isometry3::identity(),
                color_rgba: grey,
            }],
            meshes: vec![],
        },
        LinkVisual {
            name: "lf_thigh".into(),
            shapes: vec![
                ShapeVisual {
                    shape: LinkShape::Cylinder {
                        radius_m: 0.03,
                        length_m: 0.25,
                    },
                    link_from_shape: Isometry3::from_parts(
                        Translation3::new(0.125, 0.0, 0.0),
                        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), FRAC_PI_2),
                    ),
                    color_rgba: grey,
                },
                ShapeVisual {
                    shape: LinkShape::Sphere { radius_m: 0.04 },
                    link_from_shape: Isometry3::identity(),
                    color_rgba: grey,
                },
            ],
            meshes: vec![],
        },
        LinkVisual {
            name: "lf_shank".into(),
            shapes: vec![ShapeVisual {
                shape: LinkShape::Capsule {
                    radius_m: 0.02,
                    length_m: 0.25,
                },
                link_from_shape: Isometry3::translation(0.0, 0.0, -0.125),
                color_rgba: grey,
            }],
            meshes: vec![],
        },
    ]
}

/// A tetrahedron as an ASCII STL file, written by the test (no third-party mesh).
fn tiny_stl(name: &str) -> PathBuf {
    let path = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.stl"));
    let v = [
        [0.0, 0.0, 0.0],
        [0.1, 0.0, 0.0],
        [0.0, 0.1, 0.0],
        [0.0, 0.0, 0.1],
    ];
    let mut text = String::from("solid tetra\n");
    for [a, b, c] in [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]] {
        text.push_str("facet normal 0 0 0\nouter loop\n");
        for i in [a, b, c] {
            let [x, y, z] = v[i];
            text.push_str(&format!("vertex {x} {y} {z}\n"));
        }
        text.push_str("endloop\nendfacet\n");
    }
    text.push_str("endsolid tetra\n");
    std::fs::write(&path, text).expect("the test can write its mesh");
    path
}

/// Fills `frame` with a synthetic walking step at step `i`.
fn synthetic_frame(frame: &mut StepFrame, i: usize) {
    let t_s = i as f64 * DT_S;
    let x_m = 0.4 * t_s;
    frame.clear();
    for link in 0..3 {
        let pose = Isometry3::from_parts(
            Translation3::new(x_m + 0.1 * link as f64, 0.0, 0.32 - 0.1 * link as f64),
            UnitQuaternion::from_euler_angles(0.0, 0.1 * t_s.sin(), 0.0),
        );
        frame.link_poses.push((link, pose));
    }
    let guide = Point3::new(x_m - 0.05, 0.0, 2.22);
    let attachment = Point3::new(x_m, 0.0, 0.32);
    let tension_n = 117.2;
    let rope_force = (guide - attachment).normalize() * tension_n;
    frame.rope = Some(RopeFrame {
        guide_exit_world_m: guide,
        attachment_world_m: attachment,
        tension_n,
        error_force_world_n: rope_force - Vector3::z() * tension_n,
        spring_extension_m: 0.4 + 0.01 * t_s,
    });
    frame.gantry_position_m = Some([x_m - 0.05, 0.0]);
    if i % 2 == 0 {
        frame
            .contact_points_world_m
            .push(Point3::new(x_m, 0.1, 0.0));
    }
    frame.scalars.push(("power/total_w", 20.0 + t_s));
    frame.scalars.push(("velocity/commanded_x_mps", 0.4));
    frame.scalars.push(("velocity/actual_x_mps", 0.38));
}

fn write_run(recorder: &mut Recorder, steps: usize) {
    recorder.log_robot_geometry(&robot_links()).unwrap();
    recorder
        .log_gantry_geometry(&GantryVisual {
            half_footprint_m: [0.6, 0.6],
            height_m: 2.3,
        })
        .unwrap();
    let mut frame = StepFrame::default();
    for i in 0..steps {
        synthetic_frame(&mut frame, i);
        let t_s = i as f64 * DT_S;
        recorder.log_step(t_s, &frame).unwrap();
        let rope = frame.rope.expect("the synthetic frame has a rope");
        recorder
            .log_scalars(t_s, &series::rope_series(&rope))
            .unwrap();
    }
    recorder
        .log_event(0.5, EventLevel::Info, "command: walk at 0.4 m/s")
        .unwrap();
}

fn expected_moving_entities(prefix: &str) -> Vec<String> {
    let mut entities: Vec<String> = [
        "robot/base",
        "robot/lf_thigh",
        "robot/lf_shank",
        "rope",
        "springs",
        "gantry",
        "contacts",
        "forces/tension",
        "forces/radial_error",
        "forces/offload_error",
        "plots/power/total_w",
        "plots/velocity/commanded_x_mps",
        "plots/velocity/actual_x_mps",
    ]
    .iter()
    .map(|tail| format!("/{prefix}/{tail}"))
    .collect();
    for derived in [
        series::RADIAL_OFFSET_M,
        series::RADIAL_ERROR_N,
        series::GEOMETRIC_VERTICAL_ERROR_N,
        series::OFFLOAD_ERROR_N,
        series::TENSION_N,
        series::OFFLOAD_VERTICAL_N,
        series::SPRING_EXTENSION_M,
    ] {
        entities.push(format!("/{prefix}/plots/{derived}"));
    }
    entities
}

/// Every moving entity has one row per step and spans `[0, (steps − 1) dt]`.
fn assert_all_steps(contents: &Contents, prefix: &str, steps: usize) {
    let last_ns = ((steps - 1) as f64 * DT_S * 1e9).round() as i64;
    for entity in expected_moving_entities(prefix) {
        let summary = contents.recording.get(&entity).unwrap_or_else(|| {
            panic!(
                "entity {entity} missing; file has {:?}",
                contents.recording.keys()
            )
        });
        assert_eq!(summary.sim_time_rows, steps, "rows of {entity}");
        assert_eq!(
            summary.sim_time_range_ns,
            Some((0, last_ns)),
            "time range of {entity}"
        );
    }
}

#[test]
fn recording_has_every_entity_and_the_full_time_range() {
    let path = out_path("single");
    let layout = Layout {
        camera: Some(Camera {
            eye_world_m: [3.0, -4.0, 2.0],
            look_at_world_m: [0.0, 0.0, 1.0],
            follow: Some("gantry".into()),
        }),
        ..Layout::all_groups(&[])
    };
    let mut recorder = Recorder::create(&path, "offload_twin_test", "rig", layout)
        .unwrap()
        // 50 steps in batches of 16: three full batches and a partial one.
        .with_params(RecorderParams {
            flush_every_steps: 16,
            ..RecorderParams::default()
        })
        .unwrap();
    write_run(&mut recorder, STEPS);
    recorder.finish().unwrap();

    let contents = read_back(&path);
    assert_all_steps(&contents, "rig", STEPS);

    // Only simulated time: no wall-clock or tick timelines.
    assert_eq!(
        contents.timelines,
        BTreeSet::from([SIM_TIMELINE.to_owned()])
    );

    // Link shapes are static, link transforms temporal.
    let base = &contents.recording["/rig/robot/base"];
    assert!(
        base.static_components.contains("Boxes3D:half_sizes"),
        "{base:?}"
    );
    assert!(
        base.temporal_components.contains("Transform3D:translation"),
        "{base:?}"
    );
    assert!(
        base.temporal_components.contains("Transform3D:quaternion"),
        "{base:?}"
    );
    let thigh = &contents.recording["/rig/robot/lf_thigh"];
    assert!(
        thigh.static_components.contains("Cylinders3D:lengths"),
        "{thigh:?}"
    );
    assert!(
        thigh.static_components.contains("Ellipsoids3D:half_sizes"),
        "{thigh:?}"
    );
    let shank = &contents.recording["/rig/robot/lf_shank"];
    assert!(
        shank.static_components.contains("Capsules3D:lengths"),
        "{shank:?}"
    );
    let gantry = &contents.recording["/rig/gantry"];
    assert!(
        gantry.static_components.contains("Boxes3D:half_sizes"),
        "{gantry:?}"
    );
    let rope = &contents.recording["/rig/rope"];
    assert!(
        rope.temporal_components.contains("LineStrips3D:strips"),
        "{rope:?}"
    );
    let tension = &contents.recording["/rig/forces/tension"];
    assert!(
        tension.temporal_components.contains("Arrows3D:vectors"),
        "{tension:?}"
    );
    let power = &contents.recording["/rig/plots/power/total_w"];
    assert!(
        power.temporal_components.contains("Scalars:scalars"),
        "{power:?}"
    );
    assert!(
        power.static_components.contains("SeriesLines:names"),
        "{power:?}"
    );

    let events = &contents.recording["/rig/events"];
    assert_eq!(events.sim_time_rows, 1);
    assert_eq!(events.sim_time_range_ns, Some((500_000_000, 500_000_000)));

    // The blueprint store is there, with a viewport and views. The run logged
    // an event, so the blueprint was sent again at the end with the event log.
    assert_eq!(contents.blueprints, 2);
    let bp = &contents.blueprint_entities;
    assert!(bp.contains("/viewport"), "{bp:?}");
    let is_view = |e: &&String| e.matches('/').count() == 2 && e.starts_with("/view/");
    // One 3D view, the event log, the eight plot groups; no "other".
    assert_eq!(bp.iter().filter(is_view).count(), 10, "{bp:?}");
    // The properties the Rust API cannot set: the camera and the legends.
    assert_eq!(
        bp.iter().filter(|e| e.ends_with("/EyeControls3D")).count(),
        1,
        "{bp:?}"
    );
    assert_eq!(
        bp.iter().filter(|e| e.ends_with("/PlotLegend")).count(),
        8,
        "{bp:?}"
    );
}

#[test]
fn a_run_without_events_has_no_event_log_and_one_blueprint() {
    let path = out_path("no-events");
    let layout = Layout {
        groups: vec![series::POWER],
        ..Layout::default()
    };
    let mut recorder = Recorder::create(&path, "offload_twin_test", "rig", layout).unwrap();
    recorder
        .log_scalars(0.0, &[("power/total_w", 1.0)])
        .unwrap();
    recorder.finish().unwrap();
    let contents = read_back(&path);
    assert_eq!(contents.blueprints, 1);
    let is_view = |e: &&String| e.matches('/').count() == 2 && e.starts_with("/view/");
    // the 3D view and the one plot with data
    assert_eq!(
        contents.blueprint_entities.iter().filter(is_view).count(),
        2,
        "{:?}",
        contents.blueprint_entities
    );
}

#[test]
fn meshes_are_embedded_with_their_placement_and_unknown_formats_refused() {
    let path = out_path("meshes");
    let mut recorder =
        Recorder::create(&path, "offload_twin_test", "rig", Layout::default()).unwrap();
    let mut links = robot_links();
    links[1].meshes.push(MeshVisual {
        path: tiny_stl("tetra"),
        link_from_mesh: Isometry3::translation(0.05, 0.0, 0.0),
        scale: [2.0, 2.0, 2.0],
        color_rgba: [235, 140, 45, 255],
    });
    recorder.log_robot_geometry(&links).unwrap();
    recorder.finish().unwrap();
    let contents = read_back(&path);
    let mesh = &contents.recording["/rig/robot/lf_thigh/mesh_0"];
    assert!(mesh.static_components.contains("Asset3D:blob"), "{mesh:?}");
    assert!(
        mesh.static_components.contains("Asset3D:albedo_factor"),
        "{mesh:?}"
    );
    assert!(
        mesh.static_components.contains("Transform3D:scale"),
        "{mesh:?}"
    );

    let mut recorder = Recorder::create(
        &out_path("meshes-dae"),
        "offload_twin_test",
        "rig",
        Layout::default(),
    )
    .unwrap();
    let mut links = robot_links();
    links[2].meshes.push(MeshVisual {
        path: PathBuf::from("shank.dae"),
        link_from_mesh: Isometry3::identity(),
        scale: [1.0; 3],
        color_rgba: [255; 4],
    });
    let err = recorder.log_robot_geometry(&links).unwrap_err();
    assert!(
        matches!(&err, RecordError::MeshFormat { link, .. } if link == "lf_shank"),
        "{err}"
    );
    let mut links = robot_links();
    links[2].meshes.push(MeshVisual {
        path: PathBuf::from("does-not-exist.stl"),
        link_from_mesh: Isometry3::identity(),
        scale: [1.0; 3],
        color_rgba: [255; 4],
    });
    let err = recorder.log_robot_geometry(&links).unwrap_err();
    assert!(
        matches!(&err, RecordError::MeshRead { link, .. } if link == "lf_shank"),
        "{err}"
    );
}

#[test]
fn two_runs_share_one_file_side_by_side() {
    let path = out_path("two-runs");
    let stream = open_stream(
        &path,
        "offload_twin_test",
        &Layout::all_groups(&["rig", "ideal"]),
    )
    .unwrap();
    let mut rig = Recorder::with_stream(stream.clone(), "rig").unwrap();
    let mut ideal = Recorder::with_stream(stream, "ideal").unwrap();
    write_run(&mut rig, STEPS);
    write_run(&mut ideal, 20);
    rig.finish().unwrap();
    ideal.finish().unwrap(); // the last clone of the stream: the file is completed

    let contents = read_back(&path);
    assert_all_steps(&contents, "rig", STEPS);
    assert_all_steps(&contents, "ideal", 20);
}

#[test]
fn a_run_that_stops_early_keeps_its_buffered_steps() {
    let path = out_path("early-stop");
    {
        let mut recorder =
            Recorder::create(&path, "offload_twin_test", "rig", Layout::default()).unwrap();
        // 7 steps, fewer than one batch (1000): they are only buffered when the run stops.
        write_run(&mut recorder, 7);
        recorder
            .log_event(
                0.12,
                EventLevel::Error,
                "NaN in the base velocity at t = 0.12 s",
            )
            .unwrap();
        // No finish(): the recorder is dropped, as when the simulation returns an error.
    }
    let contents = read_back(&path);
    assert_all_steps(&contents, "rig", 7);
    assert_eq!(contents.recording["/rig/events"].sim_time_rows, 2);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let path = out_path("bad-input");
    let mut recorder =
        Recorder::create(&path, "offload_twin_test", "rig", Layout::default()).unwrap();
    recorder.log_robot_geometry(&robot_links()).unwrap();

    let mut frame = StepFrame::default();
    frame.link_poses.push((3, Isometry3::identity()));
    let err = recorder.log_step(0.0, &frame).unwrap_err();
    assert!(
        matches!(err, RecordError::UnknownLink { index: 3, known: 3 }),
        "{err}"
    );

    let err = recorder
        .log_step(f64::NAN, &StepFrame::default())
        .unwrap_err();
    assert!(matches!(err, RecordError::NonFiniteTime { .. }), "{err}");

    let mut frame = StepFrame::default();
    frame.scalars.push(("power/total w", 1.0));
    let err = recorder.log_step(0.0, &frame).unwrap_err();
    assert!(err.to_string().contains("power/total w"), "{err}");

    assert!(matches!(
        recorder.log_robot_geometry(&robot_links()),
        Err(RecordError::GeometryAlreadyLogged)
    ));
    assert!(Recorder::with_stream(rerun::RecordingStream::disabled(), "rig/").is_err());

    let duplicate = vec![robot_links()[0].clone(), robot_links()[0].clone()];
    let mut other = Recorder::create(
        &out_path("bad-input-2"),
        "offload_twin_test",
        "rig",
        Layout::default(),
    )
    .unwrap();
    assert!(matches!(
        other.log_robot_geometry(&duplicate),
        Err(RecordError::DuplicateLinkName { .. })
    ));
}

/// Rows of one temporal component of one entity: (sim_time in s, the values of
/// that row), in time order.
fn component_rows<C: rerun::Component>(
    path: &Path,
    entity: &str,
    component: &str,
) -> Vec<(f64, Vec<C>)> {
    let file = std::fs::File::open(path).expect("recording file exists");
    let decoder = DecoderApp::decode_eager(std::io::BufReader::new(file)).expect("an rrd file");
    let mut rows = Vec::new();
    for msg in decoder {
        let LogMsg::ArrowMsg(store_id, arrow_msg) = msg.expect("decodable message") else {
            continue;
        };
        if store_id.kind() != StoreKind::Recording {
            continue;
        }
        let chunk = Chunk::from_arrow_msg(&arrow_msg).expect("valid chunk");
        if chunk.entity_path().to_string() != entity || chunk.is_static() {
            continue;
        }
        let Some(id) = chunk
            .components_identifiers()
            .find(|c| c.to_string() == component)
        else {
            continue;
        };
        let times: Vec<f64> = chunk
            .iter_component_indices(SIM_TIMELINE.into(), id)
            .map(|(t, _)| t.as_i64() as f64 * 1e-9)
            .collect();
        let values: Vec<Vec<C>> = chunk
            .iter_component::<C>(id)
            .map(|batch| batch.to_vec())
            .collect();
        assert_eq!(times.len(), values.len(), "{entity} {component}");
        rows.extend(times.into_iter().zip(values));
    }
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    rows
}

/// The force arrows of a real run hold the mean of the samples of each control
/// period (issue 15: they must not strobe): at every control step the tension
/// arrow's length × its scale equals the mean rope tension of the
/// `timeseries.csv` samples of the period [previous control step, this one)
/// (250 Hz samples, 50 Hz control, so five per period; the sample at the
/// control step itself opens the next period), and the offload-error arrow equals the
/// mean offload error; neither arrow reaches below the floor; and the held
/// offload error changes sign on fewer than one control step in three (a
/// strobing arrow flips on nearly every one).
#[test]
fn force_arrows_hold_the_mean_of_each_control_period() {
    let out = run_binary("arrows", "scenarios/magnecko-moon-rig-walk.toml", "2");
    // the samples: t, rope tension, offload error (F_req − F_v)
    let csv = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).expect(name);
    let (t_col, tension_col, error_col) =
        (col("t_s"), col("rope_tension_n"), col("offload_error_n"));
    let samples: Vec<[f64; 3]> = lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            [t_col, tension_col, error_col].map(|c| v[c].parse::<f64>().unwrap())
        })
        .collect();
    let params = RecorderParams::default();
    let rrd = out.join("recording.rrd");
    let tension = component_rows::<rerun::components::Vector3D>(
        &rrd,
        "/run/forces/tension",
        "Arrows3D:vectors",
    );
    let error = component_rows::<rerun::components::Vector3D>(
        &rrd,
        "/run/forces/offload_error",
        "Arrows3D:vectors",
    );
    let error_origins = component_rows::<rerun::components::Position3D>(
        &rrd,
        "/run/forces/offload_error",
        "Arrows3D:origins",
    );
    assert!(tension.len() >= 90, "{} control steps", tension.len());
    assert_eq!(tension.len(), error.len());
    let mut previous_t = f64::NEG_INFINITY;
    let mut held_errors = Vec::new();
    for ((t, tv), (_, ev)) in tension.iter().zip(&error) {
        let period: Vec<&[f64; 3]> = samples
            .iter()
            .filter(|s| s[0] >= previous_t - 1e-9 && s[0] < t - 1e-9)
            .collect();
        previous_t = *t;
        if period.is_empty() {
            continue;
        }
        let n = period.len() as f64;
        let mean_tension = period.iter().map(|s| s[1]).sum::<f64>() / n;
        let mean_error = period.iter().map(|s| s[2]).sum::<f64>() / n;
        let v = tv[0].0.0;
        let length = (v[0] as f64).hypot(v[1] as f64).hypot(v[2] as f64);
        assert!(
            (length * params.tension_arrow_n_per_m - mean_tension).abs() <= 1e-4 * mean_tension,
            "t = {t}: tension arrow {} N, mean of {n} samples {mean_tension} N",
            length * params.tension_arrow_n_per_m
        );
        // the arrow shows F_v − F_req, the opposite of the CSV's offload error
        let shown = ev[0].0.0[2] as f64 * params.offload_error_arrow_n_per_m;
        assert!(
            (shown + mean_error).abs() <= 1e-4 * mean_error.abs().max(1.0),
            "t = {t}: offload-error arrow {shown} N, mean of {n} samples {} N",
            -mean_error
        );
        held_errors.push(mean_error);
    }
    for ((t, o), (_, v)) in error_origins.iter().zip(&error) {
        let (z0, dz) = (o[0].0.0[2], v[0].0.0[2]);
        assert!(
            z0 >= 0.0 && z0 + dz >= 0.0,
            "t = {t}: arrow from z = {z0} by {dz}"
        );
    }
    // A strobing arrow flips on nearly every control step (issue 15: the raw
    // 50 Hz samples alternated high and low). The held one follows the gait:
    // it may change sign on at most one control step in three.
    let changes = held_errors.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    let share = changes as f64 / (held_errors.len() - 1) as f64;
    assert!(
        share < 1.0 / 3.0,
        "the held offload error changes sign on {changes} of {} control steps",
        held_errors.len() - 1
    );
}

/// Without a rig the camera follows a point without geometry above the base
/// (`robot/<base>/camera_target`, static), not the base link, which the
/// viewer would zoom onto.
#[test]
fn a_robot_only_run_gives_the_camera_a_target_above_the_base() {
    let out = run_binary(
        "ideal-camera",
        "scenarios/magnecko-moon-ideal-walk.toml",
        "0.5",
    );
    let contents = read_back(&out.join("recording.rrd"));
    let targets: Vec<&String> = contents
        .recording
        .keys()
        .filter(|e| e.starts_with("/run/robot/") && e.ends_with("/camera_target"))
        .collect();
    assert_eq!(targets.len(), 1, "{:?}", contents.recording.keys());
    // one level below a link of the robot, which moves
    let link = targets[0].trim_end_matches("/camera_target");
    assert!(contents.recording.contains_key(link), "{link}");
    assert!(!contents.recording.keys().any(|e| e.contains("gantry")));
}
