//! The built-in base-pose controller follows the paper's protocol (start at
//! 0.32 m with a flat pitch, then pitch 0.5 rad, then yaw at 0.5 rad/s; 15 s) on
//! the built-in robot in the ideal environment at lunar and Earth gravity, without
//! falling, with its height, pitch and yaw-rate tracking errors inside the bounds
//! stated in docs/controllers.md.
//!
//! Metric: at every control step (50 Hz) after the first 1 s of each 5 s
//! segment, the error of the base height (m), of the base pitch (rad, Z-Y-X Euler
//! angle) and of the yaw rate (rad/s, base angular velocity about world z) against
//! the command; per quantity and segment the mean |error|. In the yaw segment the
//! robot steps in place, so the instantaneous yaw rate oscillates with the trot;
//! the mean yaw rate over the segment (heading change / time) is checked too.

use robot::control::pose::{PoseController, PoseParams, paper_protocol_command};
use robot::control::runner::{ClosedLoop, LoopState, RunnerParams};
use robot::control::walk::WalkParams;
use robot::magnecko;

/// Per segment: (mean |e_h| m, mean |e_pitch| rad, mean |e_yaw_rate| rad/s, steps).
type Segments = [(f64, f64, f64, f64); 3];

fn protocol(g: f64) -> (Segments, f64) {
    let params = magnecko::world_params(g);
    let world = magnecko::standing_world(params).expect("world");
    let c = PoseController::new(
        world.model(),
        WalkParams::default(),
        PoseParams::default(),
        &params.actuator,
    )
    .expect("pose");
    let mut lp =
        ClosedLoop::new(world, Box::new(c), RunnerParams::uniform_gravity(g)).expect("loop");
    let mut yaw_sum = 0.0;
    let mut per_segment = [(0.0, 0.0, 0.0, 0.0); 3];
    loop {
        let t = lp.world().time_s();
        if t >= 15.0 - 1e-9 {
            break;
        }
        lp.set_command(paper_protocol_command(t));
        let r = lp.step().unwrap_or_else(|e| panic!("g = {g}: {e}"));
        assert_eq!(r.state, LoopState::Up, "g = {g}: fell at t = {}", r.t_s);
        let seg = ((t / 5.0).floor() as usize).min(2);
        if t - 5.0 * seg as f64 >= 1.0 {
            let (_, pitch, _) = r.world_from_base.rotation.euler_angles();
            let eh =
                (r.world_from_base.translation.z - r.command.base_height_m.unwrap_or(0.0)).abs();
            let ep = (pitch - r.command.pitch_rad.unwrap_or(0.0)).abs();
            let ey = (r.base_ang_vel_world_radps.z - r.command.yaw_rate_radps).abs();
            if seg == 2 {
                yaw_sum += r.base_ang_vel_world_radps.z;
            }
            let s = &mut per_segment[seg];
            *s = (s.0 + eh, s.1 + ep, s.2 + ey, s.3 + 1.0);
        }
    }
    let mean_yaw_rate = yaw_sum / per_segment[2].3;
    for s in per_segment.iter_mut() {
        *s = (s.0 / s.3, s.1 / s.3, s.2 / s.3, s.3);
    }
    for (k, s) in per_segment.iter().enumerate() {
        println!(
            "g = {g:5.2} segment {k}: mean |e_h| {:.4} m, |e_pitch| {:.4} rad, |e_yaw_rate| {:.4} rad/s",
            s.0, s.1, s.2
        );
    }
    println!("g = {g:5.2} yaw segment: mean yaw rate {mean_yaw_rate:.4} rad/s (command 0.5)");
    (per_segment, mean_yaw_rate)
}

#[test]
fn base_pose_protocol_is_tracked_at_moon_and_earth_gravity() {
    for g in [1.62, 9.81] {
        let (seg, mean_yaw_rate) = protocol(g);
        for (k, s) in seg.iter().enumerate() {
            assert!(s.0 < 0.01, "g = {g} segment {k}: height error {} m", s.0);
            assert!(s.1 < 0.02, "g = {g} segment {k}: pitch error {} rad", s.1);
        }
        assert!(
            seg[0].2 < 0.01 && seg[1].2 < 0.01,
            "g = {g}: yaw drift while standing {seg:?}"
        );
        assert!(seg[2].2 < 0.3, "g = {g}: yaw-rate error {} rad/s", seg[2].2);
        assert!(
            (mean_yaw_rate - 0.5).abs() < 0.05,
            "g = {g}: mean yaw rate {mean_yaw_rate} rad/s"
        );
    }
}
