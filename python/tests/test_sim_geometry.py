"""Segment and capsule distances of the simulation's clearance checks, against sampling."""

from __future__ import annotations

import os

import numpy as np
from lissom.sim.geometry import capsule_distances, segment_distances

TRIALS = int(os.environ.get("LISSOM_TEST_TRIALS", "200"))


def _sampled(p0: np.ndarray, p1: np.ndarray, q0: np.ndarray, q1: np.ndarray) -> float:
    s = np.linspace(0.0, 1.0, 401)[:, None]
    a = p0 + s * (p1 - p0)
    b = q0 + s * (q1 - q0)
    return float(np.sqrt(((a[:, None, :] - b[None, :, :]) ** 2).sum(axis=-1)).min())


def test_segment_distances_match_dense_sampling() -> None:
    rng = np.random.default_rng(11)
    p0, p1, q0, q1 = (rng.normal(size=(TRIALS, 3)) for _ in range(4))
    # Degenerate cases: a point (sphere) and parallel segments.
    p1[0] = p0[0]
    q1[1] = q0[1] + (p1[1] - p0[1])
    d = segment_distances(p0, p1, q0, q1)
    assert d.shape == (TRIALS,)
    for i in range(TRIALS):
        # Sampling at 1/400 of the length overestimates by at most a little.
        assert (
            _sampled(p0[i], p1[i], q0[i], q1[i]) - 0.02 <= d[i] <= _sampled(p0[i], p1[i], q0[i], q1[i]) + 1e-9
        )


def test_capsule_distances_broadcast_over_cycles() -> None:
    rng = np.random.default_rng(12)
    n, m, k = 5, 4, 3
    a0, a1 = rng.normal(size=(n, m, 3)), rng.normal(size=(n, m, 3))
    b0, b1 = rng.normal(size=(n, k, 3)), rng.normal(size=(n, k, 3))
    ar, br = rng.uniform(0.0, 0.1, size=m), rng.uniform(0.0, 0.1, size=(n, k))
    d = capsule_distances(a0, a1, ar[None, :], b0, b1, br)
    assert d.shape == (n, m, k)
    for c in range(n):
        for i in range(m):
            for j in range(k):
                one = segment_distances(a0[c, i], a1[c, i], b0[c, j], b1[c, j])
                assert abs(d[c, i, j] - (one - ar[i] - br[c, j])) < 1e-12


def test_vectorized_segment_quaternions_match_the_single_ones() -> None:
    from lissom.sim.scene import _quat_z_to, _quats_z_to

    rng = np.random.default_rng(13)
    d = rng.normal(size=(50, 3))
    d[0] = (0.0, 0.0, -2.0)  # opposite to +z
    d[1] = (0.0, 0.0, 0.0)  # no direction
    q = _quats_z_to(d)
    for i in range(len(d)):
        assert np.allclose(q[i], _quat_z_to(d[i]), atol=1e-12)
