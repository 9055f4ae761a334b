"""Sweeps at scale on Dask distributed (``qc-mujoco sweep``).

  spec      the TOML spec: scenario, [grid], [fixed], [random] (Latin hypercube), extras
  points    the spec's runs (RunConfig, run_id = hash of the resolved configuration)
  settings  engine settings: integrator, timestep, tread contact, terrain geometry
  execute   a worker's task: a chunk of runs through engine.run_batch, graded
  rows      one run as one table row (RunRecord), metrics read generically
  extras    extra metric sets (ride: ISO 2631-1 a_w, DLC, working space)
  store     the Parquet results (parts written atomically), resume, failed rows, unreadable parts
  folder    the sweep folder's own files: results.csv only if the testbed wrote it, stale temporaries
  cluster   a local cluster or an existing scheduler (probed first)
  worker_setup  the local workers' preload: they ignore SIGINT (Ctrl-C is the command's)
  driver    running a sweep: what is missing, in chunks, parts as chunks finish
  analysis  Pareto fronts and medians per axis (numbers only)
  report    ``qc-mujoco sweep report DIR``: Markdown, PNG, CSV

    from qc_mujoco.analyses import sweep
    spec = sweep.load_spec("spec.toml")
    with sweep.connect() as client:
        sweep.run_sweep(spec, "out/sweep", client=client)
    table = sweep.ResultStore("out/sweep").read()
"""

from qc_mujoco.pipeline.cluster import connect
from qc_mujoco.analyses.sweep.driver import SweepOutcome, run_sweep
from qc_mujoco.analyses.sweep.points import RunConfig, expand
from qc_mujoco.analyses.sweep.report import write_report
from qc_mujoco.analyses.sweep.spec import SweepSpec, load_spec, parse_spec
from qc_mujoco.analyses.sweep.store import ResultStore

__all__ = ["connect", "run_sweep", "SweepOutcome", "RunConfig", "expand", "write_report", "SweepSpec", "load_spec",
           "parse_spec", "ResultStore"]
