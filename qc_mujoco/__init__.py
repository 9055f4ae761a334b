"""qc-mujoco: how far can a MuJoCo quarter-car simulation be trusted?

Modules, one concept each, passing plain data objects:
  model      MJCF models from QuarterCarParams (MjSpec), terrain geometry
  terrain    road profiles and the rolling-wheel road input the reference receives
  scenarios  scenario definitions: input, time grid, tolerance
  engine     runs a scenario in MuJoCo (mujoco.rollout)
  compare    engine vs reference metrics, contact diagnostics, verdict
  runner     one scenario end to end -> RunResult
  summary    RunResult as a table or JSON
  recording  Rerun recordings
  report     report folders (Markdown, PNG, JSON) and progress bars
  validate   the validation matrix (qc-mujoco validate); validate_plots draws it
  paper      the paper's analysis (qc-mujoco paper); paper_plots draws it
  standards  ISO 8608 road roughness, ISO 2631-1 comfort weighting
  commands   one module per subcommand of the command line (cli)
"""

import os as _os

# The linear reference works on tiny matrices (6x6 to 16x16), which OpenBLAS's worker
# threads slow down ~100x on a busy 2-core machine. Only a default: an exported value wins,
# and it takes effect only if numpy is not imported yet (the command line's case).
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

__version__ = "0.1.0"
