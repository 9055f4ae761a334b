"""qc-mujoco: how far can a MuJoCo quarter-car simulation be trusted?

The public API (``import qc_mujoco as qc``):
  run(vehicle, scenario, ...) -> RunResult   one scenario in MuJoCo and the reference, graded
  make_scenario(name, **options) -> Scenario
  RunResult, Scenario, QcError, QuarterCarParams, ICE, EV

Modules, one concept each, passing plain data objects:
  api        the public entry points above
  model      MJCF models from QuarterCarParams (MjSpec), terrain geometry
  terrain    road profiles and the rolling-wheel road input the reference receives
  scenarios  scenario definitions: input, time grid, tolerance
  engine     runs a scenario in MuJoCo (mujoco.rollout)
  compare    engine vs reference metrics, contact diagnostics, verdict
  runner     one scenario end to end -> RunResult
  summary    RunResult as a table or JSON
  recording  Rerun recordings
  report     report folders (Markdown, PNG, JSON) and progress bars
  validation the validation matrix (qc-mujoco validate)
  paper      the paper's analysis (qc-mujoco paper)
  sweep      sweeps and studies on Dask (qc-mujoco sweep, qc-mujoco study)
  standards  ISO 8608 road roughness, ISO 2631-1 comfort weighting
  commands   one module per subcommand of the command line (cli)

Importing the package has one side effect: it sets OPENBLAS_NUM_THREADS=1 in the process
environment *unless the user has set it*. The reference works on tiny matrices (6x6 to
16x16), which OpenBLAS's worker threads slow down ~100x on a busy 2-core machine; the
default only takes effect if numpy was not imported before qc_mujoco. Export the variable
to choose otherwise.
"""

import os as _os

_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"

from linear_ref import EV, ICE, QuarterCarParams  # noqa: E402
from qc_mujoco.api import make_scenario, run  # noqa: E402
from qc_mujoco.errors import QcError  # noqa: E402
from qc_mujoco.runner import RunResult  # noqa: E402
from qc_mujoco.scenarios import Scenario  # noqa: E402

__all__ = ["EV", "ICE", "QcError", "QuarterCarParams", "RunResult", "Scenario", "make_scenario", "run",
           "__version__"]
