"""Sweeps (``qc-mujoco sweep``), on the one executor (qc_mujoco.pipeline.executor).

  spec      the TOML spec: scenario, [grid], [fixed], [random] (Latin hypercube), extras
  points    the spec's runs (RunConfig, run_id = hash of the resolved configuration)
  settings  engine settings: integrator, timestep, tread contact, terrain geometry
  execute   the executor's batch function: a chunk of runs through one rollout, graded
  rows      one run as one table row (RunRecord), metrics read generically
  extras    extra metric sets (ride: ISO 2631-1 a_w, DLC, working space)
  store     the Parquet results (parts written atomically), resume, failed rows, unreadable parts
  folder    the sweep folder's own files: results.csv only if the testbed wrote it, stale temporaries
  driver    running sweeps: what is not stored, as one batch, a part per chunk
  analysis  Pareto fronts and medians per axis (numbers only)
  report    ``qc-mujoco sweep report DIR``: Markdown, PNG, CSV

    from qc_mujoco.analyses.sweep import driver, spec, store
    driver.run_sweep(spec.load_spec("spec.toml"), "out/sweep", cache=True)
    table = store.ResultStore("out/sweep").read()
"""
