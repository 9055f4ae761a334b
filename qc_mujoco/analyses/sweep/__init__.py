"""Sweeps (``qc-mujoco sweep``) on the one executor: spec (the TOML), points (its runs), settings
(engine settings), rows (a run as a table row), store (the folder: Parquet parts, resume), driver
(running them: the client's batch, a worker's chunk), analysis (Pareto fronts, medians), report.

    driver.run_sweep(spec.load_spec("spec.toml"), "out/sweep", cache=True)
"""
