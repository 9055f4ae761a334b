"""Sweeps (``qc-mujoco sweep``) on the one executor: spec (the TOML), points (its runs), settings,
rows (a run as a table row), store (the folder), driver (running them), analysis, report:
``driver.run_sweep(spec.load_spec("spec.toml"), "out/sweep", cache=True)``."""
