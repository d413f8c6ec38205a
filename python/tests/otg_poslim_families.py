"""Seeded random OTG problems with position limits, shared by the test against Ruckig and the
position-limits benchmark.

Families (``kind``):

* ``tight``: limits a few tenths of the motion around the start, the target and the target's
  hardest approach and departure (so that the target is valid);
* ``loose``: limits far from the motion (they should never be active);
* ``toward``: a current velocity towards one limit, placed at 0.3 to 1.7 times the distance
  the hardest brake needs: some states can stop inside, some cannot.

``hardest_reach`` is an oracle of its own (a fine numerical integration), independent of the
closed form in ``crates/otg/src/position_limits.rs``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

KINDS = ("tight", "loose", "toward")


def hardest_reach_up(p: float, v: float, a: float, amin: float, jerk: float) -> float:
    """Highest position reached by the hardest brake against upward motion: the acceleration
    driven at full jerk to ``amin`` (< 0) and held. Under it the position rises to one peak
    and falls for ever after, so the answer is the maximum over a long enough dense grid."""
    t_ramp = abs(a - amin) / jerk
    j = -jerk if a > amin else jerk
    v_top = v + max(a, 0.0) ** 2 / (2 * jerk)
    t_end = 1.5 * (t_ramp + max(v_top, 0.0) / -amin) + 1e-9
    t = np.linspace(0.0, t_end, 10001)
    r = np.minimum(t, t_ramp)
    # State at the end of the ramp (or at t, inside it), then constant amin.
    p_r = p + v * r + a * r**2 / 2 + j * r**3 / 6
    v_r = v + a * r + j * r**2 / 2
    a_r = a + j * r
    h = t - r
    pos = p_r + v_r * h + a_r * h**2 / 2
    return float(max(p, pos.max()))


def hardest_reach(p: float, v: float, a: float, amax: float, jerk: float) -> tuple[float, float]:
    """(lowest, highest) positions the hardest brake reaches from (p, v, a), symmetric limits."""
    hi = hardest_reach_up(p, v, a, -amax, jerk)
    lo = -hardest_reach_up(-p, -v, -a, -amax, jerk)
    return lo, hi


def draw(rng: np.random.Generator, kind: str, dofs: int) -> dict[str, Any]:
    """Keyword arguments of ``otg.Problem`` for one full-state problem with position limits."""
    vmax = rng.uniform(0.1, 10.0, dofs)
    amax = rng.uniform(0.1, 10.0, dofs)
    jmax = rng.uniform(0.1, 10.0, dofs)
    p0 = rng.uniform(-5, 5, dofs)
    pf = rng.uniform(-5, 5, dofs)
    v0 = rng.uniform(-0.9, 0.9, dofs) * vmax
    vf = rng.uniform(-0.9, 0.9, dofs) * vmax

    def headroom(v: np.ndarray, arriving: bool) -> np.ndarray:
        positive = rng.uniform(size=dofs) < 0.5
        room = np.where(positive != arriving, vmax - v, v + vmax)
        bound = np.minimum(amax, np.sqrt(2 * jmax * np.maximum(room, 0.0)))
        mag = rng.uniform(0.0, 0.95, dofs) * bound
        return np.where(positive, mag, -mag)

    a0 = headroom(v0, False)
    af = headroom(vf, True)
    lo = np.empty(dofs)
    hi = np.empty(dofs)
    for i in range(dofs):
        leave = hardest_reach(pf[i], vf[i], af[i], amax[i], jmax[i])
        arrive = hardest_reach(pf[i], -vf[i], af[i], amax[i], jmax[i])
        s_lo = min(p0[i], pf[i], leave[0], arrive[0])
        s_hi = max(p0[i], pf[i], leave[1], arrive[1])
        span = s_hi - s_lo + 0.1
        # The grid oracle may fall short of the exact reach by ~1e-8; and the target keeps a
        # window of 5 % of the motion (a target whose hardest approach touches a limit exactly
        # is what the construction covers worst).
        s_lo -= 1e-6 * (1 + abs(s_lo)) + 0.05 * span
        s_hi += 1e-6 * (1 + abs(s_hi)) + 0.05 * span
        stop = hardest_reach(p0[i], v0[i], a0[i], amax[i], jmax[i])
        if kind == "tight":
            lo[i] = min(s_lo, stop[0]) - rng.uniform(0, 0.3) * span
            hi[i] = max(s_hi, stop[1]) + rng.uniform(0, 0.3) * span
        elif kind == "loose":
            lo[i] = min(s_lo, stop[0]) - rng.uniform(1, 20) * span
            hi[i] = max(s_hi, stop[1]) + rng.uniform(1, 20) * span
        else:
            k = rng.uniform(0.3, 1.7)
            if v0[i] >= 0:
                hi[i] = max(p0[i] + k * (stop[1] - p0[i]), s_hi)
                lo[i] = s_lo - rng.uniform(0, 1) * span
            else:
                lo[i] = min(p0[i] + k * (stop[0] - p0[i]), s_lo)
                hi[i] = s_hi + rng.uniform(0, 1) * span
    return {
        "current_position": p0,
        "current_velocity": v0,
        "current_acceleration": a0,
        "target_position": pf,
        "target_velocity": vf,
        "target_acceleration": af,
        "max_velocity": vmax,
        "max_acceleration": amax,
        "max_jerk": jmax,
        "min_position": lo,
        "max_position": hi,
    }
