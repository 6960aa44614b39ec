//! Rig identification from scale readings: synthetic readings generated from
//! known spring and guide parameters plus seeded Gaussian noise must give
//! those parameters back, within the tolerances stated below; one wrap angle
//! must be reported as confounding band and friction; bad CSV files must be
//! rejected with the offending line named.
//!
//! Generator (the measurement model of `calibrate::identify`):
//! `R = W − (F₀ + kΔx + s b)·e^(s μ φ)·cos θ`, `Δx = h_ref − h`,
//! `φ = π/2 + |θ|`, `s = +1` moving down.

use offload_twin::calibrate::identify::{
    IdentifyError, IdentifyOptions, identify, parse_csv, rig_section,
};

const W_N: f64 = 15.65 * 9.81;
const H_REF_M: f64 = 0.45;
/// Truth: 117.2 N at h_ref, +2 %/m of extension, 1.0 N band, μ = 0.10.
const F0_N: f64 = 117.2;
const TREND_PER_M: f64 = 0.02;
const BAND_N: f64 = 1.0;
const MU: f64 = 0.10;

/// xorshift64* and Box–Muller: a seeded standard normal stream.
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// Readings as CSV: heights 0.2–0.7 m, both directions, the given rope
/// deflections, `repeats` passes, scale noise σ = `sigma_n`.
fn csv(deflections: &[f64], repeats: usize, sigma_n: f64, seed: u64) -> String {
    let mut noise = Noise(seed);
    let mut s = String::from("height_m,direction,reading_n,deflection_rad\n");
    for _ in 0..repeats {
        for &th in deflections {
            for dir in ["down", "up"] {
                let sgn = if dir == "down" { 1.0 } else { -1.0 };
                for k in 0..6 {
                    let h = 0.2 + 0.1 * k as f64;
                    let phi = std::f64::consts::FRAC_PI_2 + th.abs();
                    let spring = F0_N * (1.0 + TREND_PER_M * (H_REF_M - h)) + sgn * BAND_N;
                    let t = spring * (sgn * MU * phi).exp();
                    let r = W_N - t * th.cos() + sigma_n * noise.normal();
                    s.push_str(&format!("{h},{dir},{r},{th}\n"));
                }
            }
        }
    }
    s
}

#[test]
fn synthetic_readings_recover_known_parameters() {
    // 3 deflections × 2 directions × 6 heights × 3 passes = 108 readings, σ = 0.2 N.
    let text = csv(&[0.0, 0.2, 0.4], 3, 0.2, 0x5eed);
    let readings = parse_csv(&text, Some(W_N), std::f64::consts::FRAC_PI_2).expect("valid CSV");
    assert_eq!(readings.len(), 108);
    let id = identify(
        &readings,
        IdentifyOptions {
            reference_height_m: Some(H_REF_M),
        },
    )
    .expect("fit");
    assert!(id.status.is_solved(), "{:?}", id.status);
    assert!(id.confounded.is_empty(), "{:?}", id.confounded);
    let v = |j: usize| id.parameters[j].value.expect("identified");
    // Tolerances: F₀ ±0.5 N, trend ±0.01 per m, band ±0.3 N, μ ±0.01.
    assert!((v(0) - F0_N).abs() < 0.5, "force {}", v(0));
    let trend = id.trend_fraction_per_m.expect("trend identified");
    assert!((trend - TREND_PER_M).abs() < 0.01, "trend {trend}");
    assert!((v(2) - BAND_N).abs() < 0.3, "band {}", v(2));
    assert!((v(3) - MU).abs() < 0.01, "mu {}", v(3));
    // Each estimate lies within 4 of its own standard errors of the truth.
    let truth = [F0_N, F0_N * TREND_PER_M, BAND_N, MU];
    for j in 0..4 {
        let se = id.parameters[j].std_error.expect("std error");
        assert!(
            (v(j) - truth[j]).abs() < 4.0 * se,
            "{}: {} ± {se}",
            id.parameters[j].name,
            v(j)
        );
    }
    // The residuals are the noise: rms close to σ = 0.2 N.
    assert!(
        (id.rms_residual_n - 0.2).abs() < 0.05,
        "rms {}",
        id.rms_residual_n
    );
    // The pasteable section uses rig::RigParams field names.
    let rig = rig_section(&id);
    for key in [
        "[rig.spring]",
        "total_force_n =",
        "trend_fraction_per_m =",
        "friction_n =",
        "[rig.guide]",
        "friction_coefficient =",
    ] {
        assert!(rig.contains(key), "{key} missing in\n{rig}");
    }
    // ... and parses as RigParams.
    let parsed: toml::Value = toml::from_str(&rig).expect("valid TOML");
    let spring: rig::spring::SpringParams = parsed["rig"]["spring"]
        .clone()
        .try_into()
        .expect("SpringParams fields");
    assert!((spring.total_force_n - v(0)).abs() < 1e-2);
}

/// With one wrap angle the band and capstan friction are (nearly) collinear:
/// the fit says so, leaves μ unidentified, and still gets the combined
/// direction-dependent half-band b + μφF₀ right.
#[test]
fn single_wrap_angle_reports_confounding() {
    let text = csv(&[0.0], 3, 0.2, 7);
    let readings = parse_csv(&text, Some(W_N), std::f64::consts::FRAC_PI_2).expect("valid CSV");
    let id = identify(
        &readings,
        IdentifyOptions {
            reference_height_m: Some(H_REF_M),
        },
    )
    .expect("fit");
    assert_eq!(id.confounded.len(), 1, "{:?}", id.confounded);
    let c = &id.confounded[0].parameters;
    assert!(
        c.contains(&"friction_band_n".to_string()) && c.contains(&"guide_friction".to_string()),
        "{c:?}"
    );
    assert!(id.parameters[3].value.is_none());
    let combined_truth = BAND_N + MU * std::f64::consts::FRAC_PI_2 * F0_N;
    assert!(
        (id.combined_half_band_n - combined_truth).abs() < 0.05 * combined_truth,
        "{}",
        id.combined_half_band_n
    );
    assert!(rig_section(&id).contains("not separable"));
}

#[test]
fn missing_column_is_named() {
    let e = parse_csv("height_m,reading_n\n0.3,30\n", Some(W_N), 1.57).unwrap_err();
    assert!(
        matches!(e, IdentifyError::MissingColumn(ref c) if c == "direction"),
        "{e}"
    );
    assert!(e.to_string().contains("line 1"), "{e}");
    let e = parse_csv("height_m,direction,reading_n\n0.3,up,30\n", None, 1.57).unwrap_err();
    assert!(e.to_string().contains("weight_n"), "{e}");
}

#[test]
fn non_numeric_value_names_its_line() {
    let mut text = csv(&[0.0], 1, 0.0, 1);
    text.push_str("0.4,down,abc,0\n");
    let last_line = text.lines().count() as u64;
    let e = parse_csv(&text, Some(W_N), 1.57).unwrap_err();
    match &e {
        IdentifyError::Line { line, message } => {
            assert_eq!(*line, last_line, "{e}");
            assert!(
                message.contains("reading_n") && message.contains("abc"),
                "{e}"
            );
        }
        other => panic!("wrong error {other:?}"),
    }
    let e = parse_csv(
        "height_m,direction,reading_n\n0.3,sideways,30\n",
        Some(W_N),
        1.57,
    )
    .unwrap_err();
    assert!(
        e.to_string().starts_with("line 2:") && e.to_string().contains("sideways"),
        "{e}"
    );
}

#[test]
fn too_few_rows_is_an_error() {
    let text = "height_m,direction,reading_n\n0.3,up,30\n0.4,down,31\n0.5,up,30\n";
    let e = parse_csv(text, Some(W_N), 1.57).unwrap_err();
    assert!(
        matches!(
            e,
            IdentifyError::TooFewRows {
                rows: 3,
                last_line: 4,
                ..
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("lines 2 to 4"), "{e}");
}

/// The command line: a good file prints a `[rig]` section; a bad one exits 2
/// naming the line.
#[test]
fn cli_identify_prints_rig_section_and_rejects_bad_files() {
    let exe = env!("CARGO_BIN_EXE_offload-twin");
    let dir = std::env::temp_dir().join(format!("offload-twin-identify-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let good = dir.join("good.csv");
    std::fs::write(&good, csv(&[0.0, 0.2, 0.4], 2, 0.2, 3)).expect("write");
    let w = format!("{W_N}");
    let out = std::process::Command::new(exe)
        .args([
            "identify",
            good.to_str().unwrap_or_default(),
            "--robot-weight-n",
            &w,
            "--reference-height-m",
            "0.45",
        ])
        .output()
        .expect("runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("[rig.spring]") && text.contains("total_force_n"),
        "{text}"
    );
    let bad = dir.join("bad.csv");
    std::fs::write(
        &bad,
        "height_m,direction,reading_n\n0.3,up,30\n0.4,down,x\n",
    )
    .expect("write");
    let out = std::process::Command::new(exe)
        .args([
            "identify",
            bad.to_str().unwrap_or_default(),
            "--robot-weight-n",
            &w,
        ])
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("line 3"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `identify` end to end on readings made by the full dynamic rig, not by its
/// own measurement model (issue 13): `rig::Rig` with its default parameters
/// (117.2 N pack, trend 2 %/m, 1.0 N friction band, guide μ = 0.10, elastic
/// rope, the coils' moving mass), the gantry held 0, 0.5 and 1.0 m off-centre
/// (deflections up to 0.4 rad: band and guide friction need several wraps),
/// the attachment driven down from 0.7 m to 0.15 m and back at 0.05 m/s (ten
/// times the friction laws' smoothing speed, so they are saturated, as the
/// measurement model assumes), twice; a reading `W − F_z` every 0.05 m from
/// 0.6 to 0.2 m in each direction (108 readings). Fitted twice:
/// - without scale noise, the fit's bias (estimate − truth) is the
///   measurement model's own error against the dynamic rig. Measured: force
///   −0.001 N, trend −0.0008 per m, band +0.099 N, μ −0.0005. The trend's is
///   the model's `Δx = h_ref − h`: a deflected rope's extension changes by
///   about `Δh cos θ`, so the trend comes out low by up to τ (1 − cos θ) =
///   0.0016 per m at θ = 0.4 rad; the band's 0.1 N is not explained (the
///   speed-smoothing is saturated, the coils do not accelerate). Bounds: 0.05
///   N, 0.002 per m (the geometric bound), 0.2 N, 0.002;
/// - with σ = 0.2 N of seeded scale noise, within the synthetic test's
///   tolerances.
/// Both biases are printed (`--nocapture`) and in docs/calibration.md.
#[test]
fn readings_from_the_dynamic_rig_recover_its_parameters() {
    const H_START_M: f64 = 0.7;
    const H_TURN_M: f64 = 0.15;
    const SPEED_MPS: f64 = 0.05;
    const DT_S: f64 = 0.002;
    const CYCLES: usize = 2;
    // (height, direction, W − F_z, rope angle) of every reading
    let mut clean: Vec<(f64, &str, f64, f64)> = Vec::new();
    for offset_m in [0.0, 0.5, 1.0] {
        let mut params = rig::RigParams::default();
        params.gantry.mode = rig::gantry::FollowMode::Fixed;
        params.gantry.initial_offset_m = [offset_m, 0.0];
        params.switches.gantry_lag = true;
        params.switches.operator_noise = false;
        let mut r = rig::Rig::new(params, nalgebra::Vector3::new(0.0, 0.0, H_START_M), 7)
            .expect("a valid rig");
        let stroke_s = (H_START_M - H_TURN_M) / SPEED_MPS;
        let steps = (2.0 * stroke_s / DT_S).round() as usize;
        for _ in 0..CYCLES {
            let (mut next_down, mut next_up) = (0.6, 0.2);
            for k in 0..steps {
                let t = k as f64 * DT_S;
                let (h, v) = if t < stroke_s {
                    (H_START_M - SPEED_MPS * t, -SPEED_MPS)
                } else {
                    (H_TURN_M + SPEED_MPS * (t - stroke_s), SPEED_MPS)
                };
                let out = r
                    .step(
                        DT_S,
                        nalgebra::Vector3::new(0.0, 0.0, h),
                        nalgebra::Vector3::new(0.0, 0.0, v),
                    )
                    .expect("the rig steps");
                let reading = W_N - out.force_on_robot_world_n.z;
                if v < 0.0 && next_down >= 0.2 - 1e-9 && h <= next_down + 1e-9 {
                    clean.push((h, "down", reading, out.rope_angle_rad));
                    next_down -= 0.05;
                } else if v > 0.0 && next_up <= 0.6 + 1e-9 && h >= next_up - 1e-9 {
                    clean.push((h, "up", reading, out.rope_angle_rad));
                    next_up += 0.05;
                }
            }
        }
    }
    assert_eq!(clean.len(), 108);
    let truth = rig::RigParams::default();
    let fit = |sigma_n: f64, tolerances: [f64; 4], label: &str| {
        let mut noise = Noise(0xd1ce);
        let mut text = String::from("height_m,direction,reading_n,deflection_rad\n");
        for (h, dir, reading, angle) in &clean {
            let r = reading + sigma_n * noise.normal();
            text.push_str(&format!("{h},{dir},{r},{angle}\n"));
        }
        let readings = parse_csv(&text, Some(W_N), std::f64::consts::FRAC_PI_2).expect("valid CSV");
        let id = identify(
            &readings,
            IdentifyOptions {
                // the pack gives its rated force where the rig was built
                reference_height_m: Some(H_START_M),
            },
        )
        .expect("fit");
        assert!(id.status.is_solved(), "{:?}", id.status);
        assert!(id.confounded.is_empty(), "{:?}", id.confounded);
        let v = |j: usize| id.parameters[j].value.expect("identified");
        let trend = id.trend_fraction_per_m.expect("trend identified");
        let bias = [
            ("force_n", v(0) - truth.spring.total_force_n),
            (
                "trend_fraction_per_m",
                trend - truth.spring.trend_fraction_per_m,
            ),
            ("friction_band_n", v(2) - truth.spring.friction_n),
            ("guide_friction", v(3) - truth.guide.friction_coefficient),
        ];
        for ((name, b), tolerance) in bias.into_iter().zip(tolerances) {
            eprintln!(
                "identify on the dynamic rig, {label}: bias on {name} = {b:+.4} (±{tolerance})"
            );
            assert!(
                b.abs() < tolerance,
                "{label}: {name} bias {b} beyond ±{tolerance}"
            );
        }
        id.rms_residual_n
    };
    let rms_clean = fit(0.0, [0.05, 0.002, 0.2, 0.002], "no scale noise");
    assert!(rms_clean < 0.05, "model error rms {rms_clean} N");
    let rms = fit(0.2, [0.5, 0.01, 0.3, 0.01], "σ = 0.2 N");
    assert!((rms - 0.2).abs() < 0.06, "rms {rms}");
}
