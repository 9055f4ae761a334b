"""qc-mujoco: how far can a MuJoCo quarter-car simulation be trusted?

Modules, one concept each, passing plain data objects:
  model      MJCF models from QuarterCarParams (MjSpec), terrain geometry
  terrain    road profiles and the rolling-wheel road input the reference receives
  scenarios  scenario definitions: input, time grid, tolerance
  engine     runs a scenario in MuJoCo (mujoco.rollout)
  compare    engine vs reference metrics, contact diagnostics, verdict
  recording  Rerun recordings
"""

__version__ = "0.1.0"
