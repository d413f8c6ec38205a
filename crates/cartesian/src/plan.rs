//! One Cartesian plan: six coordinates relative to the target's predicted motion, planned by
//! the per-DoF OTG toward relative rest.
//!
//! Coordinates `x = [position (m); phi (rad)]`, anchored at the current orientation (so the
//! current `phi` is 0 and its rates equal the current angular velocity and acceleration exactly,
//! `J_l(0) = I`, `Jd(0, .) = 0`). The target is predicted with constant acceleration in these
//! coordinates, `x_t(t) = x_t + v_t t + a_t t^2 / 2`, and the OTG plans the error
//! `e = x - x_t(t)` from its current value to `e = de = dde = 0`. Then
//!
//! * when `e` reaches rest the tool moves exactly as the prediction, which for a target at
//!   constant linear velocity (or rotating at a constant rate about a fixed axis) is the
//!   target's true motion: the lag goes to zero in finite time, instead of the lasting lag of a
//!   servo that treats the target as at rest each cycle;
//! * a limit `|x'| <= l` on the absolute rate becomes the shifted box
//!   `-l - v_t(t) <= e' <= l - v_t(t)` on the relative one. The target's acceleration is
//!   constant so the acceleration box shift is exact; its velocity changes by `a_t t`, so the
//!   velocity box is shifted by the extreme of `v_t(t)` over the horizon the plan is used for
//!   (one cycle online: exact there; zero offline: the bound on `|v|` can then be exceeded by
//!   `|a_t| t`, as the target itself does), and online narrowed further so that the state left
//!   at the end of the cycle fits the next cycle's box (`relative_velocity_limits`). An axis
//!   whose current state does not fit next to the accelerating prediction is predicted at
//!   constant velocity for that cycle.
//!
//! The per-axis boxes come from the norm limits by `allocation.rs`; the angular acceleration and
//! jerk budgets leave room for the excess terms of `rotation_rates.rs`.
use crate::allocation::{demand_weights, water_fill, SLIVER};

/// Largest share of a limit the target's own velocity or acceleration may take: the rest is
/// the room the tool needs to catch up with it.
pub const TARGET_SHARE: Real = 0.98;

/// When the target does not fit its box (online), it is clipped to leave this share of the limit
/// to catch up with.
const MIN_ROOM_SHARE: Real = 0.05;

use crate::anchor::target_rotation_vector;
use crate::chart::reanchor_margin;
use crate::error::{validate_limits, validate_state, CURRENT, TARGET};
use crate::rotation_rates::{
    acceleration_excess_coefficient, angular_from_rates, jerk_excess_coefficients, rates_from_angular,
};
use crate::{CartesianError, CartesianLimits, CartesianState, Real, Rotation, Vec3, Vec6};
use lissom_frames::so3;
use lissom_otg::{Input, Synchronization, Trajectory};
use nalgebra::{Translation3, Unit};

/// A planned Cartesian trajectory: sample it with [`CartesianTrajectory::at`].
#[derive(Clone, Copy, Debug)]
pub struct CartesianTrajectory {
    base_from_anchor: Rotation,
    /// The axes the rotation-vector coordinates are expressed in (`chart.rs`).
    base_from_chart: Rotation,
    relative: Trajectory,
    target_position: [Real; 6],
    target_velocity: [Real; 6],
    target_acceleration: [Real; 6],
    target_limited: bool,
}

impl Default for CartesianTrajectory {
    fn default() -> Self {
        Self {
            base_from_anchor: Rotation::identity(),
            base_from_chart: Rotation::identity(),
            relative: Trajectory::new(),
            target_position: [0.0; 6],
            target_velocity: [0.0; 6],
            target_acceleration: [0.0; 6],
            target_limited: false,
        }
    }
}

impl CartesianTrajectory {
    /// Time at which the tool reaches the target's predicted motion [s]. From then on it moves
    /// with that prediction (at rest for a target at rest).
    pub fn duration_s(&self) -> Real {
        self.relative.duration_s()
    }

    /// Whether the target's velocity or acceleration had to be clipped to fit the limits next
    /// to the current state (online only; the tool then converges over several cycles).
    pub fn target_limited(&self) -> bool {
        self.target_limited
    }

    /// The target rotation vector of this plan (base-frame axes, from the anchor) [rad].
    pub fn target_rotation_vector(&self) -> Vec3 {
        self.base_from_chart
            * Vec3::new(self.target_position[3], self.target_position[4], self.target_position[5])
    }

    /// The orientation the rotation chart of this plan is anchored at (its start orientation).
    pub fn base_from_anchor(&self) -> &Rotation {
        &self.base_from_anchor
    }

    /// The axes the plan's rotation-vector coordinates and their boxes are drawn in (`chart.rs`).
    pub fn base_from_chart(&self) -> &Rotation {
        &self.base_from_chart
    }

    /// Pose, twist and acceleration at `t_s` (clamped to >= 0) after the plan's start.
    pub fn at(&self, t_s: Real) -> CartesianState {
        let t = t_s.max(0.0);
        let (mut e, mut ed, mut edd, mut jerk) = ([0.0; 6], [0.0; 6], [0.0; 6], [0.0; 6]);
        self.relative.at(t, &mut e, &mut ed, &mut edd, &mut jerk);
        let (mut x, mut xd, mut xdd) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        for i in 0..6 {
            let (p, v, a) = (self.target_position[i], self.target_velocity[i], self.target_acceleration[i]);
            x[i] = p + t * (v + 0.5 * a * t) + e[i];
            xd[i] = v + a * t + ed[i];
            xdd[i] = a + edd[i];
        }
        let u = &self.base_from_chart;
        let phi = u * Vec3::new(x[3], x[4], x[5]);
        let (w, alpha) = angular_from_rates(
            &phi,
            &(u * Vec3::new(xd[3], xd[4], xd[5])),
            &(u * Vec3::new(xdd[3], xdd[4], xdd[5])),
        );
        let rotation = so3::exp(&phi) * self.base_from_anchor;
        CartesianState {
            base_from_tool: crate::Pose::from_parts(Translation3::new(x[0], x[1], x[2]), rotation),
            twist_in_base: Vec6::new(xd[0], xd[1], xd[2], w.x, w.y, w.z),
            acceleration_in_base: Vec6::new(xdd[0], xdd[1], xdd[2], alpha.x, alpha.y, alpha.z),
        }
    }
}

/// How a plan is used.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Options {
    /// How long the plan is followed before the next replan [s]: the velocity box covers the
    /// target's velocity over it, and the angular budgets the chart's excess terms over it.
    /// 0 for an offline plan.
    pub horizon_s: Real,
    /// Online: the box always contains the current state (never leave the limits) and a target
    /// that does not fit next to it is clipped. Offline: a target outside the limits is an error.
    pub prefer_current: bool,
    /// The axes the rotation coordinates and their boxes are drawn in (`chart.rs`): carried
    /// along with the re-anchoring online, the base axes offline.
    pub base_from_chart: Rotation,
}

/// One DoF's box (absolute limits of the tool's coordinate rate).
#[derive(Clone, Copy, Debug)]
struct AxisLimits {
    velocity: Real,
    acceleration: Real,
    jerk: Real,
}

/// The relative velocity limits `(min, max)` of one DoF for a target predicted at velocity `vt`
/// and constant acceleration `at` over the horizon `h`: the absolute box shifted by the target's
/// velocity, narrowed so that the absolute motion `vt + at t + e'` stays in the box.
///
/// Online the narrowing also keeps the absolute *reach* `x' + max(x'', 0)^2 / 2j` (the velocity
/// the tool still gains if it stops accelerating at full jerk) inside the box, so that whatever
/// target the next cycle brings, predicting it at constant velocity is a problem whose start is
/// inside its limits (then the relative box is the absolute one shifted by `vt`, and the
/// relative reach is the absolute reach minus `vt`). The OTG keeps the relative reach under
/// `max` (a jerk-limited motion above it would have to cross `max`); with `x'' = at + e''` and
/// `e'' <= A - at`, `max(x'', 0)^2 <= max(e'', 0)^2 + at (2 A - at)` for `at >= 0` (and no more
/// than `max(e'', 0)^2` for `at < 0`), so the shift by `at (2 A - at) / 2j` does it. Offline
/// (no next cycle) the shift is the velocity gained ramping the target's acceleration itself
/// down, `at^2 / 2j`.
fn relative_velocity_limits(vt: Real, at: Real, axis: &AxisLimits, h: Real, online: bool) -> (Real, Real) {
    let ramp = |a: Real| {
        let a = a.max(0.0);
        if online {
            a * (2.0 * axis.acceleration - a) / (2.0 * axis.jerk)
        } else {
            a * a / (2.0 * axis.jerk)
        }
    };
    let end = vt + at * h;
    let hi = axis.velocity - (vt.max(end) + ramp(at));
    let lo = -axis.velocity - (vt.min(end) - ramp(-at));
    (lo, hi)
}

/// Whether a relative state (velocity `e`, acceleration `ea`) is one the OTG keeps inside
/// `[lo, hi]` without braking: inside, and stopping its acceleration at full jerk `j` does not
/// carry it past either limit (the OTG's own test, with its round-off allowance).
fn starts_inside(e: Real, ea: Real, lo: Real, hi: Real, j: Real) -> bool {
    let eps = 1e-12 * (1.0 + hi.abs().max(lo.abs()));
    let up = e + ea.max(0.0).powi(2) / (2.0 * j);
    let down = e - ea.min(0.0).powi(2) / (2.0 * j);
    up <= hi + eps && down >= lo - eps
}

/// The acceleration and jerk budgets for the rotation-vector rates: the angular limits minus
/// the excess of `rotation_rates.rs` at angles up to `theta_max_rad`.
fn angular_budgets(
    limits: &CartesianLimits,
    theta_max_rad: Real,
) -> Result<(Real, Real, Real), CartesianError> {
    let w_max = limits.max_angular_velocity_rad_s;
    let jerk = limits.max_angular_jerk_rad_s3;
    let inconsistent = CartesianError::AngularLimitsInconsistent { velocity: w_max, jerk };
    let mut accel = limits.max_angular_acceleration_rad_s2
        - acceleration_excess_coefficient(theta_max_rad) * w_max * w_max;
    let (k_va, k_vvv) = jerk_excess_coefficients(theta_max_rad);
    // Keep at least a quarter of the jerk for the rotation-vector profile itself; if turning
    // at full speed and acceleration would take more, lower the acceleration budget.
    let cubic = k_vvv * w_max * w_max * w_max;
    accel = accel.min((0.75 * jerk - cubic) / (k_va * w_max));
    if accel.is_nan() || accel <= 0.0 {
        return Err(inconsistent);
    }
    let jerk_budget = jerk - k_va * w_max * accel - cubic;
    if jerk_budget.is_nan() || jerk_budget <= 0.0 {
        return Err(inconsistent);
    }
    Ok((w_max, accel, jerk_budget))
}

/// Per-axis limits of one group (linear or angular) for velocity, acceleration and jerk.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct AxisBoxes {
    velocity: [Real; 3],
    acceleration: [Real; 3],
    jerk: [Real; 3],
}

impl AxisBoxes {
    /// The cube inside the ball: `limit / sqrt(3)` per axis.
    fn isotropic(v_max: Real, a_max: Real, j_max: Real) -> Self {
        let k = 1.0 / (3.0 as Real).sqrt();
        Self { velocity: [v_max * k; 3], acceleration: [a_max * k; 3], jerk: [j_max * k; 3] }
    }
}

/// Offline boxes shaped by the demand (`allocation.rs`): holding the current state and the
/// target with room to spare if possible, else the target alone (its velocity and acceleration
/// are at most TARGET_SHARE of the limits, so that always fits; the OTG then brakes the current
/// state into the box).
#[allow(clippy::too_many_arguments)]
fn shaped_boxes(
    weights: &[Real; 3],
    v0: &[Real; 6],
    a0: &[Real; 6],
    vt: &[Real; 6],
    at: &[Real; 6],
    o: usize,
    h: Real,
    (v_max, a_max, j_max): (Real, Real, Real),
) -> Option<AxisBoxes> {
    let jerk = with_floor(water_fill(&[0.0; 3], weights, j_max).unwrap_or([j_max; 3]), j_max);
    // Velocity: the target's over the horizon, and the current one plus what it gains while
    // its acceleration is ramped to zero at the jerk limit.
    let (mut vt_reach, mut v0_reach, mut at_abs, mut a0_abs) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
    for i in 0..3 {
        let d = o + i;
        vt_reach[i] = vt[d].abs().max((vt[d] + at[d] * h).abs());
        v0_reach[i] = v0[d].abs().max((v0[d] + a0[d] * a0[d].abs() / (2.0 * jerk[i])).abs());
        at_abs[i] = at[d].abs();
        a0_abs[i] = a0[d].abs();
    }
    let both = |x: &[Real; 3], y: &[Real; 3]| [x[0].max(y[0]), x[1].max(y[1]), x[2].max(y[2])];
    let velocity = water_fill(&both(&v0_reach, &vt_reach), weights, v_max)
        .or_else(|| water_fill(&vt_reach, weights, v_max))?;
    let acceleration = water_fill(&both(&a0_abs, &at_abs), weights, a_max)
        .or_else(|| water_fill(&at_abs, weights, a_max))?;
    Some(AxisBoxes {
        velocity: with_floor(velocity, v_max),
        acceleration: with_floor(acceleration, a_max),
        jerk,
    })
}

fn norm3(v: &[Real; 6], o: usize) -> Real {
    (v[o] * v[o] + v[o + 1] * v[o + 1] + v[o + 2] * v[o + 2]).sqrt()
}

fn scale3(v: &mut [Real; 6], o: usize, factor: Real) {
    for x in &mut v[o..o + 3] {
        *x *= factor;
    }
}

fn with_floor(mut l: [Real; 3], budget: Real) -> [Real; 3] {
    for li in &mut l {
        *li = li.max(SLIVER * budget);
    }
    l
}

/// Plan from `current` toward `target` into `out`. `previous` is the last target rotation
/// vector chosen (online), for the half-turn hysteresis of `anchor.rs`.
pub(crate) fn plan_into(
    current: &CartesianState,
    target: &CartesianState,
    limits: &CartesianLimits,
    options: &Options,
    previous: Option<&Vec3>,
    out: &mut CartesianTrajectory,
) -> Result<(), CartesianError> {
    validate_limits(limits)?;
    validate_state(current, &CURRENT)?;
    validate_state(target, &TARGET)?;
    let base_from_anchor = Unit::new_normalize(*current.base_from_tool.rotation.quaternion());
    let base_from_target = Unit::new_normalize(*target.base_from_tool.rotation.quaternion());
    // The rotation coordinates are expressed in the chart axes `U` (`chart.rs`): `phi = U psi`.
    let chart_from_base = options.base_from_chart.inverse();

    // Current coordinates: at the anchor, phi = 0 and the rates are w and dw/dt themselves.
    let (tw, ta) = (&current.twist_in_base, &current.acceleration_in_base);
    let p0 = current.base_from_tool.translation.vector;
    let current_w = Vec3::new(tw[3], tw[4], tw[5]);
    let (w0, alpha0) = (chart_from_base * current_w, chart_from_base * Vec3::new(ta[3], ta[4], ta[5]));
    let x0 = [p0.x, p0.y, p0.z, 0.0, 0.0, 0.0];
    let v0 = [tw[0], tw[1], tw[2], w0.x, w0.y, w0.z];
    let a0 = [ta[0], ta[1], ta[2], alpha0.x, alpha0.y, alpha0.z];

    let phi_t = target_rotation_vector(&base_from_anchor, &base_from_target, previous, &current_w);
    let (gw, ga) = (&target.twist_in_base, &target.acceleration_in_base);
    let (phid_t, phidd_t) =
        rates_from_angular(&phi_t, &Vec3::new(gw[3], gw[4], gw[5]), &Vec3::new(ga[3], ga[4], ga[5]))
            .ok_or(CartesianError::NotFinite { field: TARGET_ROTATION, index: 0, value: phi_t.norm() })?;
    let (psi_t, psid_t, psidd_t) =
        (chart_from_base * phi_t, chart_from_base * phid_t, chart_from_base * phidd_t);
    let pt = target.base_from_tool.translation.vector;
    let xt = [pt.x, pt.y, pt.z, psi_t.x, psi_t.y, psi_t.z];
    let mut vt = [gw[0], gw[1], gw[2], psid_t.x, psid_t.y, psid_t.z];
    let mut at = [ga[0], ga[1], ga[2], psidd_t.x, psidd_t.y, psidd_t.z];

    let h = options.horizon_s;
    let theta_max = limits.max_angular_velocity_rad_s * h;
    let (w_max, alpha_max, zeta_max) = angular_budgets(limits, theta_max)?;
    let groups = [
        (0, limits.max_linear_velocity_m_s, limits.max_linear_acceleration_m_s2, limits.max_linear_jerk_m_s3),
        (3, w_max, alpha_max, zeta_max),
    ];
    let mut input = Input::new(6);
    // Phase: a rest-to-rest move (and any move collinear in the six coordinates) runs every
    // DoF on one scaled profile, a straight line in position and a fixed rotation axis;
    // otherwise the OTG falls back to time synchronization (all six arrive together).
    input.synchronization = Synchronization::Phase;
    input.cycle_s = if h > 0.0 { h } else { 0.001 };
    let (mut min_v, mut min_a) = ([0.0; lissom_otg::MAX_DOFS], [0.0; lissom_otg::MAX_DOFS]);
    let mut limited = false;
    for (k, &(o, v_max, a_max, j_max)) in groups.iter().enumerate() {
        // A target moving (or accelerating) at the limit could never be caught up with: keep it
        // strictly inside (online), or refuse it (offline).
        for (values, limit, fields) in
            [(&mut vt, v_max, &VELOCITY_FIELDS), (&mut at, a_max, &ACCELERATION_FIELDS)]
        {
            let norm = norm3(values, o);
            if norm > TARGET_SHARE * limit {
                if !options.prefer_current {
                    let limit = TARGET_SHARE * limit;
                    return Err(CartesianError::TargetOutsideLimits { field: fields[k], norm, limit });
                }
                scale3(values, o, TARGET_SHARE * limit / norm);
                limited = true;
            }
        }
        let (mut dx, mut dv, mut da) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        for i in 0..3 {
            dx[i] = xt[o + i] - x0[o + i];
            dv[i] = vt[o + i] - v0[o + i];
            da[i] = at[o + i] - a0[o + i];
        }
        let weights = demand_weights(&dx, &dv, &da, a_max / j_max + v_max / a_max);
        // Online: the cube inside the ball, the same every cycle, so that the state the last
        // cycle produced is always inside this cycle's box (a box reshaped each cycle can leave
        // the current state outside it, or leave an axis no room to move); the angular cube is
        // shrunk by the re-anchoring margin (`chart.rs`) except where the current state needs
        // it. Offline: the box shaped by the demand,
        // time-optimal for straight-line moves under the norm limits.
        let chosen = if options.prefer_current {
            let mut cube = AxisBoxes::isotropic(v_max, a_max, j_max);
            if o == 3 {
                let (mu_v, mu_a) = reanchor_margin(v_max, a_max, cube.acceleration[0], cube.jerk[0], h);
                for i in 0..3 {
                    // The shrunk cube, widened (at most back to the full cube, which the margin
                    // reserves) to hold a current state that re-anchoring left just outside it:
                    // then the OTG never has to brake it, and every box stays inside the ball.
                    let (v, a, j) = (v0[o + i], a0[o + i], cube.jerk[i]);
                    let reach = (v + a.max(0.0).powi(2) / (2.0 * j)).max(-v + a.min(0.0).powi(2) / (2.0 * j));
                    let (full_v, full_a) = (cube.velocity[i], cube.acceleration[i]);
                    cube.velocity[i] = (full_v * (1.0 - mu_v)).max(reach.min(full_v));
                    cube.acceleration[i] = (full_a * (1.0 - mu_a)).max(a.abs().min(full_a));
                }
            }
            cube
        } else {
            shaped_boxes(&weights, &v0, &a0, &vt, &at, o, h, (v_max, a_max, j_max))
                .unwrap_or(AxisBoxes::isotropic(v_max, a_max, j_max))
        };
        let (lv, la, lj) = (chosen.velocity, chosen.acceleration, chosen.jerk);

        for i in 0..3 {
            let d = o + i;
            let axis = AxisLimits { velocity: lv[i], acceleration: la[i], jerk: lj[i] };
            // Whatever part of the target does not fit its box is clipped, leaving
            // MIN_ROOM_SHARE of the limit to catch up with (every box used online is at least
            // that wide: shaped ones by construction, the cube by far). Online the tool then
            // follows as closely as the limits allow and converges over several cycles; offline
            // the shaped boxes always hold the target.
            let (v_in, a_in) =
                ((lv[i] - MIN_ROOM_SHARE * v_max).max(0.0), (la[i] - MIN_ROOM_SHARE * a_max).max(0.0));
            if vt[d].abs() > v_in {
                vt[d] = vt[d].clamp(-v_in, v_in);
                limited = true;
            }
            if at[d].abs() > a_in {
                at[d] = at[d].clamp(-a_in, a_in);
                limited = true;
            }
            let online = options.prefer_current;
            let (lo, hi) = relative_velocity_limits(vt[d], at[d], &axis, h, online);
            if hi < lv[i] - v_in
                || lo > v_in - lv[i]
                || (online && !starts_inside(v0[d] - vt[d], a0[d] - at[d], lo, hi, lj[i]))
            {
                // The target's acceleration leaves no room (it would carry the tool's velocity
                // past the box within the cycle), or the current state could not follow the
                // accelerating prediction without overshooting: predict this axis at constant
                // velocity. Then the relative box is the absolute one shifted by `vt`, which
                // holds every state the previous cycle can leave (`relative_velocity_limits`).
                at[d] = 0.0;
                limited = true;
            }
            let (lo, hi) = relative_velocity_limits(vt[d], at[d], &axis, h, online);
            input.current_position[d] = x0[d] - xt[d];
            input.current_velocity[d] = v0[d] - vt[d];
            input.current_acceleration[d] = a0[d] - at[d];
            input.target_position[d] = 0.0;
            input.target_velocity[d] = 0.0;
            input.target_acceleration[d] = 0.0;
            input.max_velocity[d] = hi.max(0.0);
            min_v[d] = lo.min(0.0);
            input.max_acceleration[d] = la[i] - at[d];
            min_a[d] = -la[i] - at[d];
            input.max_jerk[d] = lj[i];
        }
    }
    input.min_velocity = Some(min_v);
    input.min_acceleration = Some(min_a);
    plan_relative(&mut input, &mut out.relative)?;
    out.base_from_anchor = base_from_anchor;
    out.base_from_chart = options.base_from_chart;
    out.target_position = xt;
    out.target_velocity = vt;
    out.target_acceleration = at;
    out.target_limited = limited;
    Ok(())
}

/// Plan the relative problem, working around two ways `lissom_otg::plan` can fail on a valid one.
fn plan_relative(input: &mut Input, relative: &mut Trajectory) -> Result<(), CartesianError> {
    let e = match lissom_otg::plan(input, relative) {
        Ok(()) => return Ok(()),
        Err(e @ lissom_otg::PlanError::InvalidInput(_)) => return Err(e.into()),
        Err(e) => e,
    };
    // Workaround for a lissom-otg bug (tests/otg_failures.txt, case 1): a DoF whose current
    // acceleration is above its limit by less than the OTG's round-off allowance (1e-12
    // relative) is neither braked nor planned, and the plan fails. Re-anchoring the rotation
    // chart produces such states (`chart.rs`); moving them onto the limit changes the start by
    // at most 1e-9 of the limit.
    if clamp_round_off(input) && lissom_otg::plan(input, relative).is_ok() {
        return Ok(());
    }
    // A valid problem whose DoFs cannot be synchronized (catching up with a target that moves
    // at nearly the limit can take one DoF minutes; no such case is known since the boxes keep
    // the start state inside, tests/otg_failures.txt would record one): plan the DoFs
    // unsynchronized, each still time-optimal and inside its limits, rather than fail the cycle.
    input.synchronization = Synchronization::None;
    lissom_otg::plan(input, relative).map_err(|_| CartesianError::Plan(e))
}

/// Move current accelerations that are outside their limits by round-off (at most 1e-9 of the
/// limit) onto the limit. Whether anything moved.
fn clamp_round_off(input: &mut Input) -> bool {
    let mut moved = false;
    for d in 0..input.dofs.min(lissom_otg::MAX_DOFS) {
        let hi = input.max_acceleration[d];
        let lo = input.min_acceleration.map_or(-hi, |m| m[d]);
        let tol = 1e-9 * hi.abs().max(lo.abs());
        let a = input.current_acceleration[d];
        if (a > hi && a <= hi + tol) || (a < lo && a >= lo - tol) {
            input.current_acceleration[d] = a.clamp(lo, hi);
            moved = true;
        }
    }
    moved
}

const TARGET_ROTATION: &str = "target.base_from_tool.rotation";
const VELOCITY_FIELDS: [&str; 2] = ["target.twist_in_base[linear]", "target.twist_in_base[angular]"];
const ACCELERATION_FIELDS: [&str; 2] =
    ["target.acceleration_in_base[linear]", "target.acceleration_in_base[angular]"];

/// An offline trajectory from `current` to `target` (which may be moving: it is met at the
/// returned duration and followed after it by its constant-acceleration prediction).
///
/// The linear limits and `|w|` hold exactly over the whole trajectory. `|dw/dt|` and
/// `|d2w/dt2|` hold up to the excess of `rotation_rates.rs` at the angle turned (none for a
/// rotation about a fixed axis, such as any rest-to-rest reorientation). A target whose own
/// velocity or acceleration is above the limits is [`CartesianError::TargetOutsideLimits`].
pub fn plan(
    current: &CartesianState,
    target: &CartesianState,
    limits: &CartesianLimits,
) -> Result<CartesianTrajectory, CartesianError> {
    let mut out = CartesianTrajectory::default();
    let options = Options { horizon_s: 0.0, prefer_current: false, base_from_chart: Rotation::identity() };
    plan_into(current, target, limits, &options, None, &mut out)?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Pose;
    use lissom_otg::MAX_DOFS;

    /// The cases of `tests/otg_failures.txt` as inputs, with what lissom-otg does wrong.
    fn saved_failures() -> Vec<(String, Input)> {
        let text = include_str!("../tests/otg_failures.txt");
        let mut cases = Vec::new();
        let mut input = Input::new(6);
        let mut expect = String::new();
        for line in text.lines().filter(|l| !l.starts_with('#')) {
            let Some((key, rest)) = line.split_once(": ") else { continue };
            let values: Vec<Real> = rest.split_whitespace().filter_map(|v| v.parse().ok()).collect();
            let mut array = [0.0; MAX_DOFS];
            array[..values.len().min(MAX_DOFS)].copy_from_slice(&values[..values.len().min(MAX_DOFS)]);
            match key {
                "case" => input = Input::new(6),
                "expect" => expect = rest.to_string(),
                "dofs" => input = Input::new(values.first().map_or(6, |&d| d as usize)),
                "synchronization" => {
                    input.synchronization =
                        if rest == "Phase" { Synchronization::Phase } else { Synchronization::None }
                }
                "cycle_s" => input.cycle_s = values[0],
                "current_position" => input.current_position = array,
                "current_velocity" => input.current_velocity = array,
                "current_acceleration" => input.current_acceleration = array,
                "target_position" => input.target_position = array,
                "target_velocity" => input.target_velocity = array,
                "target_acceleration" => input.target_acceleration = array,
                "max_velocity" => input.max_velocity = array,
                "min_velocity" => input.min_velocity = Some(array),
                "max_acceleration" => input.max_acceleration = array,
                "min_acceleration" => input.min_acceleration = Some(array),
                "max_jerk" => input.max_jerk = array,
                "debug" => cases.push((expect.clone(), input)),
                _ => {}
            }
        }
        cases
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // DoF loops over parallel arrays
    fn saved_otg_failures_are_planned() {
        let cases = saved_failures();
        assert_eq!(cases.len(), 3);
        for (k, (expect, input)) in cases.iter().enumerate() {
            let mut trajectory = Trajectory::new();
            let planned = lissom_otg::plan(input, &mut trajectory);
            // FIXME(lissom-otg): each case fails today as `expect` says. When lissom-otg is
            // fixed, the assertion for that case fails: update `expect` in the file (and for
            // case 1 remove the round-off clamp of `plan_relative`).
            match expect.as_str() {
                "error" => {
                    assert!(planned.is_err(), "case {k} plans now: see FIXME")
                }
                // Fixed in lissom-otg: the trajectory exists, never goes faster than the start
                // or the limit, and arrives.
                "plans" => {
                    assert!(planned.is_ok(), "case {k}: {planned:?}");
                    let (mut p, mut v, mut a, mut j) =
                        ([0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS]);
                    for step in 0..=1000 {
                        trajectory.at(
                            trajectory.duration_s() * step as Real / 1000.0,
                            &mut p,
                            &mut v,
                            &mut a,
                            &mut j,
                        );
                        for d in 0..input.dofs {
                            let cap = input.max_velocity[d].max(input.current_velocity[d]) + 1e-9;
                            assert!(v[d] <= cap, "case {k} dof {d}: v {} over {cap}", v[d]);
                        }
                    }
                    for d in 0..input.dofs {
                        assert!((p[d] - input.target_position[d]).abs() < 1e-9, "case {k} dof {d} misses");
                    }
                }
                other => unreachable!("case {k}: unknown expect {other:?}"),
            }
            if expect != "error_fixed_by_clamp" {
                continue;
            }
            let mut input = *input;
            plan_relative(&mut input, &mut trajectory).expect("planned with the workaround");
            let (mut p, mut v, mut a, mut j) =
                ([0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS], [0.0; MAX_DOFS]);
            trajectory.at(0.0, &mut p, &mut v, &mut a, &mut j);
            for d in 0..input.dofs {
                assert!((a[d] - input.current_acceleration[d]).abs() <= 1e-9 * input.max_acceleration[d]);
                assert!((v[d] - input.current_velocity[d]).abs() < 1e-12);
            }
            trajectory.at(trajectory.duration_s(), &mut p, &mut v, &mut a, &mut j);
            assert!(p[..input.dofs].iter().all(|x| x.abs() < 1e-9), "case {k} ends at {p:?}");
        }
    }

    fn limits() -> CartesianLimits {
        CartesianLimits {
            max_linear_velocity_m_s: 0.5,
            max_linear_acceleration_m_s2: 2.0,
            max_linear_jerk_m_s3: 20.0,
            max_angular_velocity_rad_s: 1.5,
            max_angular_acceleration_rad_s2: 4.0,
            max_angular_jerk_rad_s3: 40.0,
        }
    }

    /// One online plan along x: tool at speed `v0`, target at speed 0.2 m/s accelerating at
    /// 0.5 m/s^2 along x, 0.3 m ahead.
    fn plan_along_x(v0: Real) -> CartesianTrajectory {
        let mut current = CartesianState::at_rest(Pose::identity());
        current.twist_in_base[0] = v0;
        let mut target = CartesianState::at_rest(Pose::translation(0.3, 0.0, 0.0));
        target.twist_in_base[0] = 0.2;
        target.acceleration_in_base[0] = 0.5;
        let options =
            Options { horizon_s: 0.01, prefer_current: true, base_from_chart: Rotation::identity() };
        let mut out = CartesianTrajectory::default();
        plan_into(&current, &target, &limits(), &options, None, &mut out).expect("plan");
        out
    }

    #[test]
    fn accelerating_target_next_to_the_velocity_edge_is_predicted_at_constant_velocity() {
        // Following the accelerating prediction from 0.2 m/s is inside the cube (0.2887 m/s per
        // axis), and it is kept.
        let easy = plan_along_x(0.2);
        assert!(!easy.target_limited() && easy.target_acceleration[0] == 0.5);
        // At 0.99 of the cube's edge the relative start would be outside the box the
        // accelerating prediction leaves (it must keep 0.044 m/s for the target's acceleration):
        // this axis is predicted at constant velocity, whose box holds the start.
        let edge = 0.99 * 0.5 / (3.0 as Real).sqrt();
        let trajectory = plan_along_x(edge);
        assert!(trajectory.target_limited() && trajectory.target_acceleration[0] == 0.0);
        for k in 0..=100 {
            let s = trajectory.at(0.01 * k as Real / 100.0);
            assert!(s.twist_in_base[0] <= 0.5 / (3.0 as Real).sqrt() * (1.0 + 1e-12), "{k}: {s:?}");
        }
    }
}
