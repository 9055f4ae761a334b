"""Sweeps (``qc-mujoco sweep``) on the one executor (qc_mujoco.pipeline.executor): spec (the
TOML), points (its runs), settings (engine settings), execute (a chunk of runs on a worker),
rows (a run as a table row), extras (extra metric sets), store (Parquet parts, resume),
folder (the folder's own files), driver (running sweeps), analysis (Pareto fronts, medians),
report (``qc-mujoco sweep report DIR``).

    driver.run_sweep(spec.load_spec("spec.toml"), "out/sweep", cache=True)
    table = store.ResultStore("out/sweep").read()
"""
