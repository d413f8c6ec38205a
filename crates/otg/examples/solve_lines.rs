//! Developer tool: read problems as whitespace-separated lines from stdin and print the
//! planned duration and the final-state error per line. Used to compare with other planners.
//!
//! Line format: `dofs sync p0.. v0.. a0.. pf.. vf.. af.. vmax.. amax.. jmax..` where `sync`
//! is 0 time, 1 time-if-necessary, 2 phase, 3 none.
use lissom_otg::{plan, Input, Synchronization, Trajectory};
use std::io::BufRead;

fn main() {
    let stdin = std::io::stdin();
    for line in stdin.lock().lines() {
        let Ok(line) = line else { break };
        let x: Vec<f64> = line.split_whitespace().filter_map(|s| s.parse().ok()).collect();
        if x.len() < 2 {
            continue;
        }
        let n = x[0] as usize;
        let mut inp = Input::new(n);
        inp.synchronization = match x[1] as i32 {
            1 => Synchronization::TimeIfNecessary,
            2 => Synchronization::Phase,
            3 => Synchronization::None,
            _ => Synchronization::Time,
        };
        let f = |k: usize, i: usize| x[2 + k * n + i];
        for i in 0..n {
            inp.current_position[i] = f(0, i);
            inp.current_velocity[i] = f(1, i);
            inp.current_acceleration[i] = f(2, i);
            inp.target_position[i] = f(3, i);
            inp.target_velocity[i] = f(4, i);
            inp.target_acceleration[i] = f(5, i);
            inp.max_velocity[i] = f(6, i);
            inp.max_acceleration[i] = f(7, i);
            inp.max_jerk[i] = f(8, i);
        }
        let mut traj = Trajectory::new();
        let t0 = std::time::Instant::now();
        let res = plan(&inp, &mut traj);
        let us = t0.elapsed().as_secs_f64() * 1e6;
        if std::env::var("TIME").is_ok() {
            println!("{us}");
            continue;
        }
        match res {
            Ok(()) => {
                let mut err: f64 = 0.0;
                let mut lim: f64 = 0.0;
                for i in 0..n {
                    let p = traj.profile(i);
                    let (pe, ve, ae, _) = p.at(traj.duration_s());
                    err = err
                        .max((pe - inp.target_position[i]).abs())
                        .max((ve - inp.target_velocity[i]).abs())
                        .max((ae - inp.target_acceleration[i]).abs());
                    let (ev, ea, ej) = p.limit_excess(
                        -inp.max_velocity[i],
                        inp.max_velocity[i],
                        -inp.max_acceleration[i],
                        inp.max_acceleration[i],
                        inp.max_jerk[i],
                    );
                    lim = lim.max(ev).max(ea).max(ej);
                }
                println!(
                    "ok {:.17e} {:.3e} {:.3e} {:?}",
                    traj.duration_s(),
                    err,
                    lim,
                    &traj.independent_min_durations_s()[..n]
                );
            }
            Err(e) => println!("err {e}"),
        }
    }
}
