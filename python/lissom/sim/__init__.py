"""Simulated human-to-robot hand-over in MuJoCo (needs the ``mujoco`` package).

* :mod:`lissom.sim.scenario` -- scenario TOML files, defaults and validation.
* :mod:`lissom.sim.person` -- the person: body, gaze, the offering hand, the other arm.
* :mod:`lissom.sim.camera` -- the simulated stereo camera (noise, latency, dropouts, outliers).
* :mod:`lissom.sim.scene` -- the MuJoCo world with the LWR-IV, the person and the object.
* :mod:`lissom.sim.perception` -- the optional pan-tilt head and the camera chain (FrameGraph).
* :mod:`lissom.sim.drivers` -- what drives the arm: ``step(observation) -> command``; the
  baselines' Python stand-in.
* :mod:`lissom.sim.task` -- the hand-over task on ``lissom.Controller`` (the default driver).
* :mod:`lissom.sim.grasp` -- the grasp geometry: tool pose, reach, approach tilt, IK.
* :mod:`lissom.sim.run` -- one simulated run, its log and its metrics.
"""

from lissom.sim.scenario import Scenario, ScenarioError, load_scenario, parse_scenario, shipped_scenario

__all__ = ["Scenario", "ScenarioError", "load_scenario", "parse_scenario", "shipped_scenario"]
