//! Final-state polish: remove the round-off a finished profile carries at its end.
//!
//! The solver's reaches are closed forms; a profile built from them is exact in exact
//! arithmetic, but in f64 its end misses the target by the round-off of the values it was
//! built from. That is negligible for motions of a few seconds, and not for long ones: a
//! piece of 1e3 s at a velocity of 1e2 turns a relative error of 1e-16 into 1e-11 of
//! position, and a trajectory whose position passes 1e5 on its way carries 1e-11 per knot.
//!
//! With the piece durations fixed, the end state is linear in the piece jerks:
//!
//! ```text
//! a_end = a_0 + sum_k j_k t_k
//! v_end = v_0 + a_0 T + sum_k j_k (t_k^2 / 2 + t_k R_k)
//! p_end = p_0 + v_0 T + a_0 T^2 / 2 + sum_k j_k (t_k^3 / 6 + t_k^2 R_k / 2 + t_k R_k^2 / 2)
//! ```
//!
//! (`R_k` the time left after piece `k`). So the residual is removed by the smallest jerk
//! change `dj = G^T (G G^T)^-1 r` (the least-norm solution, a 3x3 system; 2x2 when the
//! position is free). The change is of the size of the residual, about 1e-12 relative to the
//! jerks, so the limits move by round-off only; the polished profile is still checked against
//! them, and kept only when its end is closer to the target. The duration and the piece
//! boundaries do not change, so synchronization is kept exactly.

use crate::profile::{Profile, MAX_SEGMENTS};
use crate::velocity::Limits;
use lissom_math::dd::Dd;
use lissom_math::{tol, Real};

/// End residuals below this (absolute, in p, v and a) are left alone: they are well inside
/// [`tol::FINAL_STATE`], and skipping them keeps the polish off the common path.
const TRIGGER: Real = 1e-2 * tol::FINAL_STATE;

/// Smallest jerk size, relative to the profile's largest, the correction's weights assume:
/// pieces with smaller jerks (zero: coasts and cruises) are preferred by at most the square
/// of its inverse, which keeps the weighted system well conditioned.
const WEIGHT_FLOOR: Real = 1e-3;

/// Newton rounds at most: the map is linear, so one round removes the residual up to the
/// round-off of re-integrating the knots; a second picks up what that round-off left.
const ROUNDS: usize = 3;

/// What the end of a profile must hit. `p` is `None` for the velocity interface.
#[derive(Clone, Copy, Debug)]
pub struct EndTarget {
    /// Target position (`None`: free).
    pub p: Option<Real>,
    /// Target velocity.
    pub v: Real,
    /// Target acceleration.
    pub a: Real,
}

/// Polish the pieces from index `first` on (the main profile, after any brake) so that the
/// end of `profile` hits `target`. Leaves `profile` unchanged unless the result is better.
pub fn polish(profile: &mut Profile, first: usize, target: EndTarget, lim: &Limits) {
    let Some(err_before) = residual_size(profile, target) else { return };
    if err_before <= TRIGGER || first >= profile.len() {
        return;
    }
    // The f64 knots themselves carry round-off that grows with the piece durations (a
    // velocity's last bit times a cruise of 1e3 s is 1e-10 of position), so the residual is
    // measured, and the correction applied, on knots re-integrated in double-double.
    let Some((mut best, coast)) = split_rebuilt(profile, first) else { return };
    let Some(mut best_err) = residual_size(&best, target) else { return };
    for _ in 0..ROUNDS {
        if best_err <= TRIGGER {
            break;
        }
        let Some(dj) = correction(&best, first, coast, target) else { break };
        let Some(candidate) = rebuilt(&best, first, &dj) else { break };
        let Some(err) = residual_size(&candidate, target) else { break };
        if !(err < best_err) {
            break;
        }
        best = candidate;
        best_err = err;
    }
    if best_err < err_before && within(&best, first, lim, excess_allowed(profile, first, lim)) {
        *profile = best;
    }
}

/// Largest absolute end error of `profile` against `target` (infinite if not finite).
pub(crate) fn end_error(profile: &Profile, target: EndTarget) -> Real {
    residual_size(profile, target).unwrap_or(Real::INFINITY)
}

/// Largest absolute end error, `None` if not finite.
fn residual_size(profile: &Profile, target: EndTarget) -> Option<Real> {
    let (p, v, a) = profile.end();
    let ep = target.p.map_or(0.0, |pf| (pf - p).abs());
    let e = ep.max((target.v - v).abs()).max((target.a - a).abs());
    e.is_finite().then_some(e)
}

/// `profile` re-integrated in double-double, with its longest zero-jerk main piece (a coast
/// or cruise), if any and if there is room, split in three equal parts; and the index of the
/// first part. The parts carry the correction: a jerk change of any size is representable on
/// a zero jerk, and three parts of one piece give three independent columns. (On a piece at
/// full jerk one ulp of the jerk can move the end of a long trajectory by more than the
/// residual.)
fn split_rebuilt(profile: &Profile, first: usize) -> Option<(Profile, Option<usize>)> {
    let n = profile.len();
    let coast = (first..n)
        .filter(|&k| profile.segment(k).1 == 0.0)
        .max_by(|&a, &b| profile.segment(a).0.total_cmp(&profile.segment(b).0))
        .filter(|_| n + 2 <= MAX_SEGMENTS);
    let (p0, v0, a0) = profile.knot(0);
    let mut out = Profile::start(p0, v0, a0);
    let mut state = (Dd::new(p0), Dd::new(v0), Dd::new(a0));
    let mut push = |out: &mut Profile, t: Real, j: Real, t_end: Real| {
        state = integrate_dd(t, j, state);
        out.push_with_end(t, j, Some(t_end), (state.0.value(), state.1.value(), state.2.value()))
    };
    let mut split_at = None;
    for k in 0..n {
        let (t, j) = profile.segment(k);
        let t_end = profile.end_time(k);
        if Some(k) == coast {
            let start = if k == 0 { 0.0 } else { profile.end_time(k - 1) };
            let part = t / 3.0;
            split_at = Some(out.len());
            if !(push(&mut out, part, 0.0, start + part)
                && push(&mut out, part, 0.0, start + 2.0 * part)
                && push(&mut out, (t - 2.0 * part).max(0.0), 0.0, t_end))
            {
                return None;
            }
        } else if !push(&mut out, t, j, t_end) {
            return None;
        }
    }
    // A part may have been dropped as zero-length (a coast of a few ulps): then the split
    // is not usable.
    let split_at = split_at.filter(|_| out.len() == n + 2);
    Some((out, split_at))
}

/// The jerk change of the pieces from `first` on that removes the residual to first order
/// (exactly, but for round-off: the map is linear): on the three parts of the split coast
/// when there is one, else the weighted least-norm change over all pieces.
fn correction(
    profile: &Profile,
    first: usize,
    coast: Option<usize>,
    target: EndTarget,
) -> Option<[Real; MAX_SEGMENTS]> {
    let n = profile.len();
    let t_start = if first == 0 { 0.0 } else { profile.end_time(first - 1) };
    let t_total = profile.duration() - t_start;
    if !(t_total > 0.0) {
        return None;
    }
    let (p, v, a) = profile.end();
    // Rows scaled by T, T^2 and T^3 so that the system is of order one.
    let rows = if target.p.is_some() { 3 } else { 2 };
    let r = [
        (target.a - a) / t_total,
        (target.v - v) / (t_total * t_total),
        target.p.map_or(0.0, |pf| (pf - p) / (t_total * t_total * t_total)),
    ];
    let column = |k: usize| {
        let (t, _) = profile.segment(k);
        let tau = t / t_total;
        let rho = (profile.duration() - profile.end_time(k)).max(0.0) / t_total;
        [tau, tau * (tau / 2.0 + rho), tau * (tau * tau / 6.0 + tau * rho / 2.0 + rho * rho / 2.0)]
    };
    // Without a coast: minimize sum (dj_k / q_k)^2 with q_k the size of the piece's jerk, so
    // that the change goes where it is representable.
    let j_scale = (first..n).map(|k| profile.segment(k).1.abs()).fold(0.0, Real::max);
    let weight = |k: usize| match coast {
        Some(c) => Real::from(u8::from(k >= c && k < c + 3)),
        None => {
            let q = profile.segment(k).1.abs().max(WEIGHT_FLOOR * j_scale);
            if q > 0.0 {
                (j_scale / q) * (j_scale / q)
            } else {
                1.0
            }
        }
    };
    let mut m = [[0.0; 3]; 3];
    for k in first..n {
        let g = column(k);
        let w = weight(k);
        for r_i in 0..rows {
            for c in 0..rows {
                m[r_i][c] += w * g[r_i] * g[c];
            }
        }
    }
    let y = solve(m, r, rows)?;
    let mut dj = [0.0; MAX_SEGMENTS];
    for k in first..n {
        let g = column(k);
        dj[k] = weight(k) * (0..rows).map(|i| g[i] * y[i]).sum::<Real>();
    }
    Some(dj)
}

/// `profile` with the jerk changes `dj` on the pieces from `first` on, its knots integrated
/// in double-double and rounded once, its segment end times kept.
fn rebuilt(profile: &Profile, first: usize, dj: &[Real; MAX_SEGMENTS]) -> Option<Profile> {
    let (p0, v0, a0) = profile.knot(0);
    let mut out = Profile::start(p0, v0, a0);
    let mut state = (Dd::new(p0), Dd::new(v0), Dd::new(a0));
    for k in 0..profile.len() {
        let (t, j) = profile.segment(k);
        let j = if k >= first { j + dj[k] } else { j };
        state = integrate_dd(t, j, state);
        let end = (state.0.value(), state.1.value(), state.2.value());
        if !out.push_with_end(t, j, Some(profile.end_time(k)), end) {
            return None;
        }
    }
    Some(out)
}

/// [`crate::profile::integrate`] in double-double.
fn integrate_dd(t: Real, j: Real, (p, v, a): (Dd, Dd, Dd)) -> (Dd, Dd, Dd) {
    let t = Dd::new(t);
    let tj = t * Dd::new(j);
    let a_half = Dd { hi: a.hi * 0.5, lo: a.lo * 0.5 };
    let tj_half = Dd { hi: tj.hi * 0.5, lo: tj.lo * 0.5 };
    let p1 = p + t * (v + t * (a_half + tj.div_f(6.0)));
    let v1 = v + t * (a + tj_half);
    (p1, v1, a + tj)
}

/// Solve the symmetric positive semi-definite `rows x rows` system `m y = r` by Gaussian
/// elimination with partial pivoting; `None` when it is singular to working precision.
fn solve(mut m: [[Real; 3]; 3], mut r: [Real; 3], rows: usize) -> Option<[Real; 3]> {
    let scale = (0..rows).map(|i| m[i][i]).fold(0.0, Real::max);
    if !(scale > 0.0) {
        return None;
    }
    for c in 0..rows {
        let pivot = (c..rows).max_by(|&x, &y| m[x][c].abs().total_cmp(&m[y][c].abs()))?;
        if !(m[pivot][c].abs() > 1e-14 * scale) {
            return None;
        }
        m.swap(c, pivot);
        r.swap(c, pivot);
        for below in c + 1..rows {
            let f = m[below][c] / m[c][c];
            for k in c..rows {
                m[below][k] -= f * m[c][k];
            }
            r[below] -= f * r[c];
        }
    }
    let mut y = [0.0; 3];
    for c in (0..rows).rev() {
        let s: Real = (c + 1..rows).map(|k| m[c][k] * y[k]).sum();
        y[c] = (r[c] - s) / m[c][c];
    }
    y.iter().all(|x| x.is_finite()).then_some(y)
}

/// How far the polished main profile may exceed the limits: round-off, or what the unpolished
/// one already does (a profile is never made worse).
fn excess_allowed(profile: &Profile, first: usize, lim: &Limits) -> (Real, Real, Real) {
    let (v_eps, a_eps) = lim.round_off();
    let (ev, ea, ej) = profile.limit_excess_from(first, lim.vmin, lim.vmax, lim.amin, lim.amax, lim.jerk);
    (ev.max(v_eps), ea.max(a_eps), ej.max(tol::limit_slack(lim.jerk)))
}

fn within(profile: &Profile, first: usize, lim: &Limits, allowed: (Real, Real, Real)) -> bool {
    let (ev, ea, ej) = profile.limit_excess_from(first, lim.vmin, lim.vmax, lim.amin, lim.amax, lim.jerk);
    ev <= allowed.0 && ea <= allowed.1 && ej <= allowed.2
}
