"""What the command line shows: `qc-mujoco --help` lists every subcommand with its help line,
and the same lines whichever subcommand follows -h (cli's stand-ins read as the modules' own);
each subcommand's --help works; `qc-mujoco run` imports no analysis package."""

import pkgutil
import re
import subprocess
import sys

import pytest

import qc_mujoco.cli
from qc_mujoco.cli import main

# One subcommand per module of qc_mujoco.cli (cli's rule): found on disk, not in cli.
COMMANDS = sorted(m.name for m in pkgutil.iter_modules(qc_mujoco.cli.__path__) if not m.name.startswith("_"))
# What `qc-mujoco run` must not import: the analyses and what only they use.
ANALYSES = ("qc_mujoco.analyses.validation", "qc_mujoco.analyses.paper", "qc_mujoco.analyses.sweep", "qc_mujoco.analyses.studies", "dask", "distributed",
            "matplotlib", "scipy.signal")


def _help(capsys, monkeypatch, *argv) -> str:
    monkeypatch.setenv("COLUMNS", "300")  # argparse wraps to the terminal: one line per subcommand
    with pytest.raises(SystemExit) as exit_:
        main(list(argv))
    out = capsys.readouterr()
    assert exit_.value.code == 0 and out.err == "", out.err
    return out.out


def _listed(overview: str) -> dict:
    """subcommand -> help line, from the COMMAND block of the top-level help."""
    block = overview.split("\n  COMMAND\n", 1)[1].split("\n\n", 1)[0]
    return dict(re.fullmatch(r" {4}(\S+) +(\S.*)", line).groups() for line in block.splitlines())


def test_help_lists_every_subcommand_with_its_help_line(capsys, monkeypatch):
    listed = _listed(_help(capsys, monkeypatch, "--help"))
    assert sorted(listed) == COMMANDS
    assert all(len(text.split()) >= 4 for text in listed.values()), listed  # a sentence, not a stub


@pytest.mark.parametrize("name", COMMANDS)
def test_the_overview_is_the_same_whichever_subcommand_follows(name, capsys, monkeypatch):
    # `qc-mujoco -h` prints cli's stand-in lines only; `qc-mujoco -h NAME` has NAME's line
    # from NAME's own module.
    assert _help(capsys, monkeypatch, "-h", name) == _help(capsys, monkeypatch, "-h")


@pytest.mark.parametrize("name", COMMANDS)
def test_each_subcommand_has_its_own_help(name, capsys, monkeypatch):
    text = _help(capsys, monkeypatch, name, "--help")
    assert text.startswith(f"usage: qc-mujoco {name} ") and "-h, --help" in text


def test_an_unknown_subcommand_is_a_usage_error_naming_the_real_ones(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["nonsense"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "invalid choice: 'nonsense'" in err
    assert all(f"'{name}'" in err for name in COMMANDS), err


def test_run_imports_no_analysis_package(tmp_path):
    # `python -m qc_mujoco run ...` in a fresh interpreter, a whole short run; at exit the
    # wrapper writes every module then loaded (however it was imported) to a file.
    listing = tmp_path / "modules.txt"
    wrapper = ("import atexit, runpy, sys\n"
               f"atexit.register(lambda: open({str(listing)!r}, 'w').write('\\n'.join(sys.modules)))\n"
               "runpy.run_module('qc_mujoco', run_name='__main__', alter_sys=True)")
    proc = subprocess.run([sys.executable, "-c", wrapper, "run", "--scenario", "road_step", "--duration", "0.2",
                           "--no-recording", "--cache", str(tmp_path / "cache")],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0 and "verdict: PASS" in proc.stdout, proc.stderr[-2000:]
    loaded = set(listing.read_text().split())
    assert {"mujoco", "qc_mujoco.pipeline.runner", "qc_mujoco.cli.run"} <= loaded  # the listing is the run's
    assert sorted(m for m in loaded if m.startswith(ANALYSES)) == []
