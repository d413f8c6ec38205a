//! Seeded random observation streams into `Controller::step`: targets that move, vanish and
//! come back in bursts, outliers and NaN in vision, NaN and jumps in the measured state, late
//! and missed cycles, people near and far who look away, torque spikes, random plans (some
//! from the wrong state or for a time already past), new tasks and resets. Every cycle must
//! return without panicking a finite command within the joint limits (jerk as the acceleration
//! difference over the cycle).
//!
//! `LISSOM_CONTROLLER_TRIALS` sets the number of trials (default 6, each 600 cycles);
//! `LISSOM_CONTROLLER_SEED` the first seed.

#![allow(clippy::needless_range_loop)] // joint loops read clearer with the index

mod common;

use common::*;
use lissom_controller::*;
use lissom_test_support::Rng;

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// A rest-to-rest-or-not plan from `start` to a random joint position inside the limits, at a
/// random fraction of them (a failed plan is returned as the OTG left it: the controller must
/// reject what it cannot use).
fn random_plan(rng: &mut Rng, start: &JointState, limits: &JointLimitSet) -> Option<JointTrajectory> {
    let fraction = rng.uniform(0.2, 1.0);
    let mut input = lissom_otg::Input::new(7);
    for i in 0..7 {
        let (lo, hi) = (limits.position_min_rad[i], limits.position_max_rad[i]);
        input.current_position[i] = start.q[i];
        input.current_velocity[i] = start.qd[i];
        input.current_acceleration[i] = start.qdd[i];
        input.target_position[i] = rng.uniform(0.7 * lo, 0.7 * hi);
        input.max_velocity[i] = fraction * limits.velocity_max_rad_s[i];
        input.max_acceleration[i] = fraction * limits.acceleration_max_rad_s2[i];
        input.max_jerk[i] = fraction * limits.jerk_max_rad_s3[i];
    }
    let mut piece = lissom_otg::Trajectory::new();
    match lissom_otg::plan(&input, &mut piece) {
        Ok(()) => JointTrajectory::from_pieces(&[piece]).ok(),
        Err(e) if e.trajectory_usable() => JointTrajectory::from_pieces(&[piece]).ok(),
        Err(_) => None,
    }
}

fn track_primitive() -> ControlPrimitive {
    ControlPrimitive::track_object(Vec3::zeros(), flange_rotation(&Q0), StopCondition::Never)
}

/// One trial: `cycles` cycles of a random stream; panics with the seed and cycle on a command
/// that is not finite or passes a limit.
fn trial(seed: u64, cycles: usize, seen: &mut Vec<(SupervisorState, Option<Mode>)>) {
    let mut rng = Rng::new(seed);
    let mut config = config();
    if rng.unit() < 0.7 {
        // A Cartesian reference faster than the joints can follow near a stretched arm.
        config.cartesian.velocity_max_m_s = rng.uniform(0.4, 3.0);
        config.cartesian.acceleration_max_m_s2 = rng.uniform(1.0, 10.0);
        config.cartesian.jerk_max_m_s3 = rng.uniform(5.0, 100.0);
        config.cartesian.angular_velocity_max_rad_s = rng.uniform(1.0, 4.0);
    }
    let limits = config.joint_limits;
    let mut controller = controller_with(config);
    let mut command = Command::new(7);
    let p0 = flange_in_base(&Q0);
    let center = p0 + Vec3::new(rng.uniform(0.0, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-0.2, 0.3));
    let sway = Vec3::new(rng.uniform(0.0, 0.3), rng.uniform(0.0, 0.5), rng.uniform(0.0, 0.3));
    let rate = rng.uniform(0.3, 4.0);
    let target = |t: Real| center + sway * (rate * t).sin();
    let latency_s = rng.uniform(0.03, 0.1);
    let vision_every = 2 + (rng.next_u64() % 5) as usize;

    let mut t = 0.0;
    let mut q = Q0;
    let mut qd = [0.0; 7];
    let mut qdd_prev = [0.0; 7];
    let mut gap_until = -1.0;
    let mut looking = true;
    let mut near = false;
    let mut pending_plan: Option<(JointTrajectory, Real)> = None;
    let mut just_reset = false;
    for k in 0..cycles {
        // The clock: mostly on time, sometimes late, missed, repeated or NaN.
        let r = rng.unit();
        let t_obs = if k == 0 {
            t
        } else if r < 0.006 {
            t += 1.35 * CYCLE_S;
            t
        } else if r < 0.01 {
            t += 2.0 * CYCLE_S;
            t
        } else if r < 0.012 {
            t
        } else if r < 0.014 {
            Real::NAN
        } else {
            t += CYCLE_S;
            t
        };
        // The measured state: the command (a perfect robot), sometimes NaN or a jump (not in
        // the cycle after a reset, which restarts from it).
        let mut q_meas = q;
        let qd_meas = qd;
        let r = rng.unit();
        if !just_reset && r < 0.004 {
            q_meas[(rng.next_u64() % 7) as usize] = Real::NAN;
        } else if !just_reset && r < 0.008 {
            q_meas[(rng.next_u64() % 7) as usize] += rng.uniform(-0.6, 0.6);
        }
        // Vision: gaps, bursts of late measurements, outliers, NaN.
        if rng.unit() < 0.004 {
            gap_until = t + rng.uniform(0.1, 1.5);
        }
        let mut vision = Vec::new();
        if t >= gap_until && k % vision_every == 0 {
            let burst = if rng.unit() < 0.05 { 2 + (rng.next_u64() % 5) as usize } else { 1 };
            for b in 0..burst {
                let capture = t - latency_s - b as Real * 0.03;
                let mut p = target(capture)
                    + Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0))
                        * 0.005;
                if rng.unit() < 0.05 {
                    p += Vec3::new(0.3, -0.2, 0.25);
                }
                if rng.unit() < 0.003 {
                    p.x = Real::NAN;
                }
                vision.push(VisionMeasurement { t_s: capture, object_in_base_m: p });
            }
        }
        // The person: far or near (an arm reaching toward the tool), looking or not, each for
        // a while (with speed and separation monitoring a person near the tool stops the arm,
        // so the far spells are where the plans and switches run).
        if rng.unit() < 0.01 {
            looking = !looking;
        }
        if rng.unit() < 0.01 {
            near = !near;
        }
        let human = if rng.unit() < 0.05 {
            None
        } else {
            let (x_m, y_m) = (rng.uniform(0.9, 1.8), rng.uniform(-0.5, 0.5));
            // Far: the hand hangs at the person's side.
            let hand = if near {
                flange_in_base(&q) + Vec3::new(0.05, 0.0, 0.0)
            } else {
                Vec3::new(x_m, y_m - 0.25, 0.9)
            };
            let mut h = person_at(t, x_m, y_m, hand);
            h.looking = Some(looking);
            Some(h)
        };
        let mut tau = [0.0; 7];
        if rng.unit() < 0.003 {
            tau[(rng.next_u64() % 7) as usize] = rng.uniform(-100.0, 100.0);
        }
        // Plans: from the controller's own prediction, from the commanded state with a time
        // already past, or from a random state.
        let plan_now = pending_plan.take();
        if plan_now.is_none() && rng.unit() < 0.006 {
            let kind = rng.unit();
            if kind < 0.6 {
                if let Some((t1, predicted)) = controller.predict_switch_state(t + rng.uniform(0.0, 0.3)) {
                    pending_plan = random_plan(&mut rng, &predicted, &limits).map(|p| (p, t1));
                }
            } else if kind < 0.8 {
                let start = *controller.commanded();
                pending_plan = random_plan(&mut rng, &start, &limits).map(|p| (p, t - 0.5));
            } else {
                let mut start = JointState::at_rest(&Q0);
                for i in 0..7 {
                    start.q[i] += rng.uniform(-0.3, 0.3);
                }
                pending_plan = random_plan(&mut rng, &start, &limits).map(|p| (p, t + 0.05));
            }
        }
        let update =
            plan_now.as_ref().map(|(p, t1)| PlanUpdate { t1_s: *t1, trajectory: p, object_in_base_m: None });
        let obs = Observation {
            t_s: t_obs,
            q_rad: &q_meas,
            qd_rad_s: &qd_meas,
            tau_ext_n_m: Some(&tau),
            vision: &vision,
            human: human.as_ref(),
            new_plan: update,
        };
        controller.step(&obs, &mut command);
        just_reset = false;
        if !seen.contains(&(command.state, command.mode)) {
            seen.push((command.state, command.mode));
        }

        let finite = command.q_rad[..7].iter().chain(&command.qd_rad_s[..7]).chain(&command.qdd_rad_s2[..7]);
        assert!(finite.into_iter().all(|x| x.is_finite()), "seed {seed} cycle {k}: command not finite");
        for i in 0..7 {
            let what = format!("seed {seed} cycle {k} ({:?}, {:?})", command.state, command.mode);
            let (qi, qdi, qddi) = (command.q_rad[i], command.qd_rad_s[i], command.qdd_rad_s2[i]);
            assert!(
                qi >= limits.position_min_rad[i] - LIMIT_TOLERANCE
                    && qi <= limits.position_max_rad[i] + LIMIT_TOLERANCE,
                "{what}: joint {i} position {qi}"
            );
            let excess = joint_limit_excess(&limits, i, qdi, qddi, Some(qdd_prev[i]), CYCLE_S);
            assert!(excess.is_none(), "{what}: {excess:?}");
            qdd_prev[i] = qddi;
        }
        q.copy_from_slice(&command.q_rad[..7]);
        qd.copy_from_slice(&command.qd_rad_s[..7]);

        // The task layer: a new tracking task now and then; after a fault or a stop that asks
        // for a new task, a reset (not always at once).
        let stuck = command.status.is_fault() || command.replan_requested;
        if (stuck && rng.unit() < 0.05) || rng.unit() < 0.002 {
            controller.reset();
            just_reset = true;
            assert!(controller.load(&JointTrajectory::with_capacity(7), &[track_primitive()]));
        } else if k == 0 || rng.unit() < 0.002 {
            let _ = controller.load(&JointTrajectory::with_capacity(7), &[track_primitive()]);
        }
    }
}

#[test]
fn random_observation_streams_keep_every_command_finite_and_within_the_limits() {
    let trials = env_u64("LISSOM_CONTROLLER_TRIALS", 6);
    let seed0 = env_u64("LISSOM_CONTROLLER_SEED", 0x5EED_0013);
    let mut seen = Vec::new();
    for n in 0..trials {
        trial(seed0.wrapping_add(n), 600, &mut seen);
    }
    // The streams reach the states and modes the limits must hold in (not a quiet loop).
    if trials >= 6 {
        for wanted in [
            (SupervisorState::Executing, Some(Mode::TargetTracking)),
            (SupervisorState::Executing, Some(Mode::TrajectorySwitch)),
            (SupervisorState::Suspended, Some(Mode::TargetTracking)),
            (SupervisorState::Stopping, Some(Mode::TargetTracking)),
        ] {
            assert!(seen.contains(&wanted), "never in {wanted:?}; seen {seen:?}");
        }
    }
}
