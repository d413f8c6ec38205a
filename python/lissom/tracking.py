"""Kalman filters for a target's position and pose from noisy, late, irregular measurements.

>>> from lissom import tracking
>>> tracker = tracking.PositionTracker(measurement_noise_m=0.005, process_noise=1.0,
...                                    model="constant_velocity")   # or "constant_acceleration"
>>> tracker.update(0.0, [0.5, 0.0, 1.0])     # True: used; False: gated out as an outlier
True
>>> p, v = tracker.predict(0.08)             # numpy (3,) each, at the control time
>>> tracker.status(0.08)
'tracking'

Measurements carry their *capture* time ``t_s``; predictions are at any time, usually the
control time (later than the capture time by the vision latency). A measurement older than the
newest one is applied at its own time and the later ones are re-applied (up to
``TRACKER_HISTORY_LEN`` kept); one older than everything kept returns False with
``last_outcome == "too_old"``.

Models (process noise is white noise on the highest derivative, discretized exactly):

* ``"constant_velocity"``: state ``[p; v]``, ``process_noise`` in m^2/s^3 (default 1.0).
* ``"constant_acceleration"``: state ``[p; v; a]``, ``process_noise`` in m^2/s^5 (default 1.0).
* ``"imm"``: an interacting multiple model bank of such filters, blended by the probability
  that the target currently moves as each assumes. The default bank is for an object held by
  a person: a quiet constant velocity (``process_noise``, default 1e-5 m^2/s^3, lasting 60 s on
  average), a swing with constant acceleration (0.03 m^2/s^5, 20 s) and a jolt with constant
  velocity (0.3 m^2/s^3, 0.3 s: a stop or a sudden start). ``imm_modes=[(model,
  process_noise, mean_sojourn_s), ...]`` (2 or 3 modes) replaces it; ``process_noise``, when
  given, is the first mode's. State and covariance ``[p; v; a]``; ``mode_probabilities(t_s)``
  tells which mode explains the motion. Outliers are measurements no mode explains.

  One bank for all motions, against one filter tuned per motion (RMSE relative to the
  per-axis noise on the synthetic trajectories of python/tests/test_tracking.py): still 0.37
  (0.27), constant velocity 0.37 (0.43), sinusoid 0.73 (0.74), abrupt stop 0.46 (0.79).

  ``imm_modes=SWAYING_IMM_MODES`` adds a fourth mode, ``"oscillator"``: a harmonic oscillator
  about a drifting centre whose frequency the filter learns from the motion (an extended Kalman
  filter with the squared frequency in its state; white jerk noise ``process_noise`` in
  m^2/s^5). It is for a target that sways back and forth; ``oscillator_frequency_hz(t_s)``
  reports what it learnt. On the same trajectories: still 0.35, constant velocity 0.36,
  sinusoid 0.45, abrupt stop 0.45, and 0.5 to 1 Hz sways about 0.4 where the default bank gets
  1.0 to 1.8 (python/tests/test_tracking_oscillator.py). Not the default: on minimum-jerk
  reaches back and forth it is as accurate but about three times as over-confident (NEES). The
  oscillator is an IMM mode only.

:class:`PoseTracker` adds an error-state filter on SO(3) with constant angular velocity
(``angular_process_noise`` in rad^2/s^3) and gates position and orientation together.

Status: ``"uninitialized"`` before the first measurement, ``"tracking"``, and ``"lost"`` once no
measurement has been accepted for more than ``lost_after_s``; the next measurement then restarts
the filter. Bad numbers raise :class:`lissom.InvalidInputError` naming the argument;
an estimate asked before any measurement raises :class:`TrackingError`.
"""

from __future__ import annotations

from lissom import _native
from lissom._native import TRACKER_HISTORY_LEN, TrackingError

__all__ = ["SWAYING_IMM_MODES", "TRACKER_HISTORY_LEN", "PoseTracker", "PositionTracker", "TrackingError"]

#: The default IMM bank plus an oscillator mode (``ImmConfig::hand_held_swaying`` in Rust), for
#: ``PositionTracker(model="imm", imm_modes=SWAYING_IMM_MODES)``.
SWAYING_IMM_MODES = _native.PositionTracker.swaying_imm_modes()


class PositionTracker(_native.PositionTracker):
    """Kalman filter on a target's position.

    Keyword arguments (all optional): ``measurement_noise_m`` (per-axis std, m),
    ``process_noise`` (spectral density, see the module docs), ``model``, ``imm_modes``,
    ``initial_velocity_std_m_s``, ``initial_acceleration_std_m_s2`` (default 5 m/s^2, 1 m/s^2
    for ``"imm"``), ``gate_probability``
    (probability a good measurement passes the chi-square gate; 1 disables it),
    ``lost_after_s`` and ``restart_after_outliers`` (restart from the newest measurement after
    that many in a row are gated out, e.g. after an abrupt stop; 0 never).

    Methods: ``update(t_s, position, covariance=None) -> bool``, ``predict(t_s) -> (p, v)``,
    ``predict_state(t_s) -> (p, v, a)``, ``covariance(t_s)``, ``mode_probabilities(t_s)``,
    ``oscillator_frequency_hz(t_s)``, ``status(t_s)``, ``reset()``. Attributes:
    ``last_outcome``, ``last_mahalanobis2`` (for ``"imm"`` the smallest over its modes),
    ``last_accepted_s``, ``counts``,
    ``gate_threshold``, ``model``, ``imm_modes``, ``state_dim``.
    """

    __slots__ = ()


class PoseTracker(_native.PoseTracker):
    """Kalman filter on a target's pose (position filter plus SO(3) error-state filter).

    ``update(t_s, parent_from_object)`` takes a 4x4 rigid transform, optionally with
    ``position_covariance`` (3, 3, m^2) and ``rotation_covariance`` (3, 3, rad^2, of the left
    error rotation vector). ``predict(t_s)`` returns ``(parent_from_object, linear_velocity,
    angular_velocity)``; ``frame_motion(t_s)`` returns the five arrays that
    :func:`lissom.frames.point_in_parent` takes for a moving task frame.
    """

    __slots__ = ()
