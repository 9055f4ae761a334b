"""`qc-mujoco run` writes its recording without importing pandas (recording.pandas_hidden): the
recording is the one a process with pandas writes, and pandas imports as usual afterwards.

Each command runs in a fresh interpreter (this one may hold pandas already).
"""

from __future__ import annotations

import subprocess
import sys

from qc_mujoco.recording import pandas_hidden
from qc_mujoco.recording.viewer import viewer_executable

RUN = ["run", "--scenario", "road_step", "--duration", "0.3", "--no-cache", "--no-advice"]


def _fresh(code: str, cwd) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, timeout=300)
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout.split()[-1]


def test_the_command_writes_the_same_recording_without_importing_pandas(tmp_path):
    hidden = _fresh("import sys\nfrom qc_mujoco.cli import main\n"
                    f"assert main({RUN + ['--rrd', 'hidden.rrd']!r}) == 0\n"
                    "print('pandas' in sys.modules)", tmp_path)
    assert hidden == "False"
    # The same run with pandas imported first: pyarrow then goes through pandas' checks.
    shown = _fresh("import sys, pandas\nfrom qc_mujoco.cli import main\n"
                   f"assert main({RUN + ['--rrd', 'shown.rrd']!r}) == 0\n"
                   "print('pandas' in sys.modules)", tmp_path)
    assert shown == "True"
    rerun = viewer_executable() or "rerun"
    compared = subprocess.run([rerun, "rrd", "compare", "hidden.rrd", "shown.rrd"], capture_output=True,
                              text=True, cwd=tmp_path, timeout=300)
    assert compared.returncode == 0, compared.stdout + compared.stderr


def test_pandas_imports_as_usual_once_the_block_is_left(tmp_path):
    out = _fresh("import sys\nfrom qc_mujoco.recording import pandas_hidden\n"
                 "with pandas_hidden():\n"
                 "    try:\n        import pandas\n    except ImportError:\n        refused = True\n"
                 "    else:\n        refused = False\n"
                 "import pandas\nprint(refused and hasattr(pandas, 'DataFrame'))", tmp_path)
    assert out == "True"


def test_with_pandas_already_imported_nothing_changes():
    import pandas

    finders = list(sys.meta_path)
    with pandas_hidden():
        assert sys.meta_path == finders  # no finder refusing pandas
        import pandas as again  # served from sys.modules
    assert again is pandas and sys.meta_path == finders
