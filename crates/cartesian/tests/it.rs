//! Behaviour of the Cartesian OTG: exact arrival, limits at dense sampling, zero-lag tracking
//! of a moving target (against a rest-target servo), half turns, continuity across target
//! jumps, and typed errors.

#![allow(clippy::panic)]

mod common;

use common::{
    angular, limits, linear, pose_error, random_moving_state, random_state_in_cube, state, trials, Peaks, Rng,
};
use lissom_cartesian::rotation_rates::{acceleration_excess_coefficient, jerk_excess_coefficients};
use lissom_cartesian::{plan, CartesianError, CartesianGenerator, CartesianState, Pose, Real, Vec3, Vec6};
use lissom_frames::so3;
use nalgebra::{Quaternion, Translation3, Unit};
use std::f64::consts::PI;

const CYCLE_S: Real = 0.01;

/// Sub-samples per cycle at which the commanded motion is checked between cycle outputs.
const SUBSAMPLES: usize = 10;

/// Record the peaks of the plan the last update made, sampled densely over the cycle it is
/// followed for (from its start state `current`), ending at the state the update returned.
fn record_cycle(generator: &CartesianGenerator, current: &CartesianState, peaks: &mut Peaks) {
    let l = *generator.limits();
    let dt = CYCLE_S / SUBSAMPLES as Real;
    let mut previous = *current;
    for k in 1..=SUBSAMPLES {
        let s = generator.trajectory().at(k as Real * dt);
        peaks.record(&l, &s, Some((&previous, dt)));
        previous = s;
    }
}

/// Run the generator closed-loop toward a fixed target until it reports finished (plus a few
/// cycles), recording peaks. Returns the final state and the number of cycles.
fn run_to(
    generator: &mut CartesianGenerator,
    start: CartesianState,
    target: &CartesianState,
    peaks: &mut Peaks,
) -> (CartesianState, usize) {
    let l = *generator.limits();
    let mut current = start;
    let mut finished_for = 0;
    for cycle in 0..5000 {
        let update = generator.update(&current, target, CYCLE_S).expect("valid input");
        peaks.record(&l, &update.state, Some((&current, CYCLE_S)));
        record_cycle(generator, &current, peaks);
        current = update.state;
        if update.finished {
            finished_for += 1;
            if finished_for > 3 {
                return (current, cycle);
            }
        }
    }
    (current, 5000)
}

#[test]
fn reaches_a_static_target_pose_exactly() {
    let mut rng = Rng::new(1);
    let l = limits();
    let n = trials(60);
    let (mut worst_p, mut worst_angle, mut worst_v): (Real, Real, Real) = (0.0, 0.0, 0.0);
    let mut peaks = Peaks::default();
    for trial in 0..n {
        let start = if trial % 2 == 0 {
            CartesianState::at_rest(rng.pose())
        } else {
            random_state_in_cube(&mut rng, &l)
        };
        let target = CartesianState::at_rest(rng.pose());
        // Offline: the sampled end of the plan is the target.
        let trajectory = plan(&start, &target, &l).expect("plan");
        let end = trajectory.at(trajectory.duration_s());
        let (dp, da) = pose_error(&end.base_from_tool, &target.base_from_tool);
        assert!(dp < 1e-9 && da < 1e-9, "offline trial {trial}: {dp:e} m, {da:e} rad");
        // Online, closed loop.
        let mut generator = CartesianGenerator::new(l).expect("limits");
        let (last, cycles) = run_to(&mut generator, start, &target, &mut peaks);
        assert!(cycles < 5000, "trial {trial} did not finish");
        let (dp, da) = pose_error(&last.base_from_tool, &target.base_from_tool);
        worst_p = worst_p.max(dp);
        worst_angle = worst_angle.max(da);
        worst_v = worst_v.max(last.twist_in_base.norm());
    }
    println!(
        "static targets ({n} trials, online): worst position {worst_p:.2e} m, angle {worst_angle:.2e} rad, \
         residual twist {worst_v:.2e}; peak/limit {:.6}",
        peaks.max()
    );
    assert!(worst_p < 1e-9 && worst_angle < 1e-9 && worst_v < 1e-9);
    assert!(peaks.max() <= 1.0 + 1e-9, "{peaks:?}");
}

#[test]
fn online_output_holds_every_limit_toward_moving_and_jumping_targets() {
    // Random start states and targets that move (inside the limits) and jump every 0.4 s; the
    // commanded motion is checked at every cycle output and at SUBSAMPLES points inside each
    // cycle: speeds and accelerations as norms, jerk as the change of acceleration per sample
    // interval (the mean jerk over it, bounded by its supremum).
    let mut rng = Rng::new(2);
    let l = limits();
    let mut peaks = Peaks::default();
    let n = trials(20);
    for _ in 0..n {
        let mut generator = CartesianGenerator::new(l).expect("limits");
        // Start inside the per-axis cube the generator keeps its own output in; the targets
        // may move at up to 80 % of the norm limits in any direction.
        let mut current = random_state_in_cube(&mut rng, &l);
        let mut target = random_moving_state(&mut rng, &l);
        for cycle in 0..300 {
            if cycle % 40 == 0 {
                target = random_moving_state(&mut rng, &l);
            }
            let update = generator.update(&current, &target, CYCLE_S).expect("valid");
            peaks.record(&l, &update.state, Some((&current, CYCLE_S)));
            record_cycle(&generator, &current, &mut peaks);
            current = update.state;
        }
    }
    println!("online, moving/jumping targets ({n} runs x 300 cycles): peak/limit {peaks:?}");
    assert!(peaks.max() <= 1.0 + 1e-9, "{peaks:?}");
    // The limits are used, not merely respected: the tool runs at full speed somewhere.
    assert!(peaks.v > 0.99 && peaks.w > 0.99, "{peaks:?}");
}

#[test]
fn offline_plan_holds_limits_at_dense_sampling() {
    let mut rng = Rng::new(3);
    let l = limits();
    let n = trials(40);
    let dt = 1e-3;
    let mut rest_peaks = Peaks::default();
    let (mut excess_alpha, mut excess_zeta): (Real, Real) = (0.0, 0.0);
    for trial in 0..n {
        // Rest to rest: exact limits (the rotation is about a fixed axis).
        let start = CartesianState::at_rest(rng.pose());
        let target = CartesianState::at_rest(rng.pose());
        let trajectory = plan(&start, &target, &l).expect("plan");
        let steps = (trajectory.duration_s() / dt).ceil() as usize + 2;
        let mut previous = trajectory.at(0.0);
        for k in 1..=steps {
            let s = trajectory.at(k as Real * dt);
            rest_peaks.record(&l, &s, Some((&previous, dt)));
            previous = s;
        }
        // From a moving start: the excess over the angular acceleration and jerk limits stays
        // inside the bound documented in rotation_rates.rs at the angle turned.
        let start = random_moving_state(&mut rng, &l);
        let trajectory = plan(&start, &target, &l).expect("plan");
        let steps = (trajectory.duration_s() / dt).ceil() as usize + 2;
        let mut previous = trajectory.at(0.0);
        let w_max = l.max_angular_velocity_rad_s;
        for k in 1..=steps {
            let s = trajectory.at(k as Real * dt);
            // The chart angle: the geodesic angle, or up to pi + 0.2 when the plan took the
            // long way round near a half turn (anchor.rs).
            let angle = so3::angle_between(&start.base_from_tool.rotation, &s.base_from_tool.rotation);
            let theta = if angle > PI - 0.25 { PI + 0.2 } else { angle };
            let alpha = angular(&s.acceleration_in_base).norm();
            let alpha_bound =
                l.max_angular_acceleration_rad_s2 + acceleration_excess_coefficient(theta) * w_max * w_max;
            assert!(alpha <= alpha_bound * (1.0 + 1e-9), "trial {trial}: |alpha| {alpha} > {alpha_bound}");
            let zeta = angular(&((s.acceleration_in_base - previous.acceleration_in_base) / dt)).norm();
            let (k_va, k_vvv) = jerk_excess_coefficients(theta + w_max * dt);
            let zeta_bound = l.max_angular_jerk_rad_s3
                + (k_va - 0.5) * w_max * l.max_angular_acceleration_rad_s2
                + k_vvv * w_max.powi(3);
            assert!(zeta <= zeta_bound * (1.0 + 1e-6), "trial {trial}: jerk {zeta} > {zeta_bound}");
            assert!(linear(&s.twist_in_base).norm() <= l.max_linear_velocity_m_s * (1.0 + 1e-9));
            assert!(angular(&s.twist_in_base).norm() <= w_max * (1.0 + 1e-9));
            excess_alpha = excess_alpha.max(alpha / l.max_angular_acceleration_rad_s2);
            excess_zeta = excess_zeta.max(zeta / l.max_angular_jerk_rad_s3);
            previous = s;
        }
    }
    println!(
        "offline dense sampling ({n} rest-to-rest plans): peak/limit {rest_peaks:?}; from moving starts: \
         |alpha|/limit {excess_alpha:.4}, |jerk|/limit {excess_zeta:.4}"
    );
    assert!(rest_peaks.max() <= 1.0 + 1e-9, "{rest_peaks:?}");
}

#[test]
fn rest_to_rest_is_a_straight_line_at_the_full_speed_limit() {
    // The norm limit is used along the direction of motion (not split per axis): a long
    // diagonal move reaches |v| = limit, and every intermediate position is on the segment.
    let l = limits();
    let start =
        CartesianState::at_rest(Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), so3::exp(&Vec3::zeros())));
    let rotation = Vec3::new(0.3, -0.9, 0.5);
    let end_position = Vec3::new(0.8, -0.5, 0.3);
    let target =
        CartesianState::at_rest(Pose::from_parts(Translation3::from(end_position), so3::exp(&rotation)));
    let trajectory = plan(&start, &target, &l).expect("plan");
    let (mut peak_v, mut off_line, mut off_axis): (Real, Real, Real) = (0.0, 0.0, 0.0);
    let direction = end_position.normalize();
    for k in 0..=1000 {
        let s = trajectory.at(trajectory.duration_s() * k as Real / 1000.0);
        let p = s.base_from_tool.translation.vector;
        off_line = off_line.max((p - direction * p.dot(&direction)).norm());
        let phi = so3::log(&s.base_from_tool.rotation);
        off_axis = off_axis.max(phi.cross(&rotation.normalize()).norm());
        peak_v = peak_v.max(linear(&s.twist_in_base).norm());
    }
    println!("straight line: duration {:.4} s, peak speed {peak_v:.6} m/s (limit 0.5), off line {off_line:.1e} m, off axis {off_axis:.1e} rad", trajectory.duration_s());
    assert!(off_line < 1e-12 && off_axis < 1e-12);
    assert!((peak_v - l.max_linear_velocity_m_s).abs() < 1e-9, "peak {peak_v}");
}

/// Target moving with constant linear velocity and rotating at a constant rate about a fixed
/// axis; returns (position lag m, velocity error m/s, angle lag rad, angular velocity error)
/// over the last second of a 6 s run. `rest_servo`: give the generator the target as if at rest.
fn track_constant_velocity(rest_servo: bool) -> (Real, Real, Real, Real) {
    let l = limits();
    let v = Vec3::new(0.12, -0.05, 0.08);
    let w = Vec3::new(0.1, 0.25, -0.2);
    let start_position = Vec3::new(0.4, 0.1, -0.2);
    let target_at = |t: Real| {
        let pose = Pose::from_parts(
            Translation3::from(start_position + v * t),
            so3::exp(&(w * t)) * so3::exp(&Vec3::new(0.0, 1.0, 0.0)),
        );
        state(pose, Vec6::new(v.x, v.y, v.z, w.x, w.y, w.z), Vec6::zeros())
    };
    let mut generator = CartesianGenerator::new(l).expect("limits");
    let mut current = CartesianState::at_rest(Pose::identity());
    let mut worst = (0.0 as Real, 0.0 as Real, 0.0 as Real, 0.0 as Real);
    let n_cycles = 600;
    for k in 0..n_cycles {
        let t = k as Real * CYCLE_S;
        let mut target = target_at(t);
        if rest_servo {
            target.twist_in_base = Vec6::zeros();
        }
        let update = generator.update(&current, &target, CYCLE_S).expect("valid");
        current = update.state;
        if k >= n_cycles - 100 {
            let truth = target_at(t + CYCLE_S);
            let (dp, da) = pose_error(&current.base_from_tool, &truth.base_from_tool);
            let dv = (linear(&current.twist_in_base) - v).norm();
            let dw = (angular(&current.twist_in_base) - w).norm();
            worst = (worst.0.max(dp), worst.1.max(dv), worst.2.max(da), worst.3.max(dw));
        }
    }
    worst
}

#[test]
fn tracks_a_constant_velocity_target_with_zero_lag_where_a_rest_servo_lags() {
    let moving = track_constant_velocity(false);
    let rest = track_constant_velocity(true);
    println!(
        "constant-velocity target, last second of 6 s: moving-target OTG lag {:.2e} m, {:.2e} m/s, {:.2e} rad, {:.2e} rad/s; \
         rest-target servo lag {:.2e} m, {:.2e} m/s, {:.2e} rad, {:.2e} rad/s",
        moving.0, moving.1, moving.2, moving.3, rest.0, rest.1, rest.2, rest.3
    );
    assert!(moving.0 < 1e-9 && moving.1 < 1e-9 && moving.2 < 1e-9 && moving.3 < 1e-9, "{moving:?}");
    assert!(rest.0 > 1e-3 && rest.2 > 1e-3, "{rest:?}");
}

#[test]
fn half_turns_do_not_flip_the_direction_of_rotation() {
    // The target sits about pi away and wobbles across pi by +-0.05 rad, so the short way
    // flips between +z and -z. The tool must keep turning one way and arrive.
    let l = limits();
    let mut generator = CartesianGenerator::new(l).expect("limits");
    let mut current = CartesianState::at_rest(Pose::identity());
    let (mut reversals, mut last_sign, mut log_flips, mut last_log_sign) = (0, 0.0 as Real, 0, 0.0 as Real);
    for k in 0..600 {
        let t = k as Real * CYCLE_S;
        let angle = PI + 0.05 * (2.0 * PI * 3.0 * t).sin() * if t < 2.5 { 1.0 } else { 0.0 };
        let target_rotation = so3::exp(&Vec3::new(0.0, 0.0, angle));
        // The short way as `log` sees it from the tool: its axis flips while the target is
        // about a half turn away, which is what would reverse a naive controller.
        let short = so3::log(&(target_rotation * current.base_from_tool.rotation.inverse()));
        if short.norm() > PI - 0.1 {
            if last_log_sign != 0.0 && short.z.signum() != last_log_sign {
                log_flips += 1;
            }
            last_log_sign = short.z.signum();
        }
        let target =
            CartesianState::at_rest(Pose::from_parts(Translation3::new(0.0, 0.0, 0.0), target_rotation));
        current = generator.update(&current, &target, CYCLE_S).expect("valid").state;
        let wz = current.twist_in_base[5];
        if wz.abs() > 1e-9 {
            if last_sign != 0.0 && wz.signum() != last_sign {
                reversals += 1;
            }
            last_sign = wz.signum();
        }
    }
    let error = so3::angle_between(&current.base_from_tool.rotation, &so3::exp(&Vec3::new(0.0, 0.0, PI)));
    println!("half turn: {log_flips} flips of the short way seen, {reversals} reversals of the tool's turn; final error {error:.1e} rad");
    assert!(log_flips > 0, "the scenario must make the short way flip");
    assert_eq!(reversals, 0);
    assert!(error < 1e-9);

    // Offline to exactly pi about several axes: arrives exactly, turning by pi, not 3 pi.
    for axis in [Vec3::x(), Vec3::new(1.0, 1.0, 0.0).normalize(), Vec3::new(-0.2, 0.5, 0.9).normalize()] {
        let start = CartesianState::at_rest(Pose::identity());
        let target = CartesianState::at_rest(Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.0),
            so3::exp(&(axis * PI)),
        ));
        let trajectory = plan(&start, &target, &l).expect("plan");
        let (_, da) =
            pose_error(&trajectory.at(trajectory.duration_s()).base_from_tool, &target.base_from_tool);
        assert!(da < 1e-9, "axis {axis:?}: {da:e}");
        let mid = trajectory.at(0.5 * trajectory.duration_s());
        let turned = so3::angle_between(&start.base_from_tool.rotation, &mid.base_from_tool.rotation);
        assert!((turned - 0.5 * PI).abs() < 1e-6, "midway turned {turned}");
    }
}

#[test]
fn online_output_is_continuous_across_target_jumps() {
    // Each cycle the output moves at most what the limits allow in one cycle: pose by the
    // speed limit, twist by the acceleration limit, acceleration by the jerk limit.
    let l = limits();
    let mut rng = Rng::new(5);
    let mut generator = CartesianGenerator::new(l).expect("limits");
    let mut current = CartesianState::at_rest(rng.pose());
    let mut target = CartesianState::at_rest(rng.pose());
    let (mut jumps, mut worst): (usize, Real) = (0, 0.0);
    for k in 0..1500 {
        if k % 25 == 0 {
            target = random_moving_state(&mut rng, &l);
            jumps += 1;
        }
        let next = generator.update(&current, &target, CYCLE_S).expect("valid").state;
        let (dp, da) = pose_error(&next.base_from_tool, &current.base_from_tool);
        let dv = linear(&(next.twist_in_base - current.twist_in_base)).norm();
        let dw = angular(&(next.twist_in_base - current.twist_in_base)).norm();
        let ratios = [
            dp / (l.max_linear_velocity_m_s * CYCLE_S),
            da / (l.max_angular_velocity_rad_s * CYCLE_S),
            dv / (l.max_linear_acceleration_m_s2 * CYCLE_S),
            dw / (l.max_angular_acceleration_rad_s2 * CYCLE_S),
        ];
        for (which, r) in ratios.into_iter().enumerate() {
            if r > worst {
                worst = r;
                if r > 1.0 + 1e-9 {
                    println!("cycle {k}: ratio {which} = {r}");
                }
            }
        }
        current = next;
    }
    println!("continuity over {jumps} target jumps: worst per-cycle change / limit x cycle = {worst:.6}");
    assert!(worst <= 1.0 + 1e-9, "{worst}");
}

#[test]
fn bad_input_gives_typed_errors_naming_the_field() {
    let l = limits();
    let mut generator = CartesianGenerator::new(l).expect("limits");
    let good = CartesianState::at_rest(Pose::identity());

    let mut bad = good;
    bad.twist_in_base[4] = Real::NAN;
    match generator.update(&bad, &good, CYCLE_S) {
        Err(CartesianError::NotFinite { field: "current.twist_in_base", index: 4, value }) => {
            assert!(value.is_nan())
        }
        other => panic!("{other:?}"),
    }
    let mut bad = good;
    bad.base_from_tool.translation.vector.y = Real::INFINITY;
    match generator.update(&good, &bad, CYCLE_S) {
        Err(CartesianError::NotFinite { field: "target.base_from_tool.translation", index: 1, .. }) => {}
        other => panic!("{other:?}"),
    }
    let mut bad = good;
    bad.acceleration_in_base[0] = Real::NAN;
    assert!(matches!(
        generator.update(&good, &bad, CYCLE_S),
        Err(CartesianError::NotFinite { field: "target.acceleration_in_base", index: 0, .. })
    ));
    let mut bad = good;
    bad.base_from_tool.rotation = Unit::new_unchecked(Quaternion::new(1.0, 0.1, 0.0, 0.0));
    match generator.update(&good, &bad, CYCLE_S) {
        Err(CartesianError::NotUnitQuaternion { field: "target.base_from_tool.rotation", norm }) => {
            assert!((norm - (1.01 as Real).sqrt()).abs() < 1e-12)
        }
        other => panic!("{other:?}"),
    }
    let mut bad_limits = l;
    bad_limits.max_angular_jerk_rad_s3 = -1.0;
    assert_eq!(
        CartesianGenerator::new(bad_limits).err(),
        Some(CartesianError::Limit { field: "max_angular_jerk_rad_s3", value: -1.0 })
    );
    bad_limits = l;
    bad_limits.max_linear_velocity_m_s = Real::NAN;
    assert!(matches!(
        plan(&good, &good, &bad_limits),
        Err(CartesianError::Limit { field: "max_linear_velocity_m_s", .. })
    ));
    assert_eq!(generator.update(&good, &good, 0.0).err(), Some(CartesianError::CycleTime { value: 0.0 }));
    assert!(matches!(generator.update(&good, &good, Real::NAN), Err(CartesianError::CycleTime { .. })));
    // Offline, a target faster than the limits cannot be met.
    let mut fast = good;
    fast.twist_in_base[3] = 2.0;
    match plan(&good, &fast, &l) {
        Err(CartesianError::TargetOutsideLimits { field, norm, limit }) => {
            assert_eq!(field, "target.twist_in_base[angular]");
            assert!((norm - 2.0).abs() < 1e-12 && (limit - 0.98 * 1.5).abs() < 1e-15);
        }
        other => panic!("{other:?}"),
    }
    // Online, the same target is followed as fast as allowed, and flagged.
    let update = generator.update(&good, &fast, CYCLE_S).expect("online clips");
    assert!(update.target_limited);
    // Angular jerk too small even for the chart's cubic term over one cycle at full speed.
    bad_limits = l;
    bad_limits.max_angular_jerk_rad_s3 = 1e-3;
    generator.set_limits(bad_limits);
    assert!(matches!(
        generator.update(&good, &good, CYCLE_S),
        Err(CartesianError::AngularLimitsInconsistent { .. })
    ));
    // Error messages name the field.
    let message =
        CartesianError::NotFinite { field: "current.twist_in_base", index: 4, value: Real::NAN }.to_string();
    assert!(message.contains("current.twist_in_base[4]"), "{message}");
}
