"""A validation matrix small enough for a test (~10 s with the figures), shared by the tests
of validate: one car, three timesteps of the road step, one pothole cell and the default stops
cell, a 5 s multisine period, the lift-off pothole at three timesteps (the fewest the order
fit takes)."""

import dataclasses

from qc_mujoco.analyses import validation

TINY = validation.QUICK.replace(
    name="tiny", vehicles=("ice",), convergence_scenarios=("road_step",),
    convergence_timesteps=(2e-3, 1e-3, 5e-4), mode_timesteps=(1e-3, 1e-4, 1e-5),
    map_speeds=(1.0,), map_depths=(0.03,), map_lengths=(0.6,), fr_period_s=5.0, fr_periods=1,
    contact_cases=(dataclasses.replace(validation.config.LIFT_OFF_POTHOLE, timesteps=(1e-3, 5e-4, 2.5e-4)),),
    contact_vehicles=("ice",))
