//! Developer tool: read problems in the `solve_lines` format from stdin and print the mean and
//! percentiles of the fastest of `REPEAT` (default 20) plans of each, in microseconds. For
//! profiling the core without the Python bindings; side-by-side numbers come from `bench/`.
use lissom_otg::{plan, Input, Synchronization, Trajectory};
use std::io::BufRead;

fn parse(line: &str) -> Option<Input> {
    let x: Vec<f64> = line.split_whitespace().filter_map(|s| s.parse().ok()).collect();
    let n = *x.first()? as usize;
    if x.len() != 2 + 9 * n {
        return None;
    }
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
    Some(inp)
}

fn main() {
    let repeat: usize = std::env::var("REPEAT").ok().and_then(|s| s.parse().ok()).unwrap_or(20);
    let inputs: Vec<Input> =
        std::io::stdin().lock().lines().map_while(Result::ok).filter_map(|l| parse(&l)).collect();
    let mut traj = Trajectory::new();
    let mut best_us: Vec<f64> = inputs
        .iter()
        .map(|inp| {
            (0..repeat)
                .map(|_| {
                    let t0 = std::time::Instant::now();
                    let _ = std::hint::black_box(plan(std::hint::black_box(inp), &mut traj));
                    t0.elapsed().as_secs_f64() * 1e6
                })
                .fold(f64::INFINITY, f64::min)
        })
        .collect();
    best_us.sort_by(f64::total_cmp);
    let n = best_us.len().max(1);
    let mean = best_us.iter().sum::<f64>() / n as f64;
    let pct = |q: f64| best_us[((q * n as f64) as usize).min(n - 1)];
    println!(
        "n {} mean {mean:.3} median {:.3} p99 {:.3} max {:.3}",
        best_us.len(),
        pct(0.5),
        pct(0.99),
        pct(1.0)
    );
}
