"""Simulation: the MJCF models built from QuarterCarParams, the terrain geoms, and the engine
that runs them (MuJoCo's rollout). The layer that imports mujoco."""
