"""The command line imports only the subcommand it runs; its stand-ins say what the modules say."""

import argparse
import importlib
import subprocess
import sys

import pytest

from qc_mujoco import cli


@pytest.mark.parametrize("name", list(cli.SUBCOMMANDS))
def test_each_stand_in_has_the_modules_own_help(name):
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers()
    importlib.import_module(f"qc_mujoco.commands.{name}").register(sub)
    (action,) = sub._choices_actions
    assert action.help == cli.SUBCOMMANDS[name]


def test_run_does_not_import_the_analyses():
    # A whole short run through the command line, in a fresh interpreter.
    code = ("import sys; from qc_mujoco import cli\n"
            "assert cli.main(['run', '--scenario', 'road_step', '--duration', '0.2', '--no-recording']) == 0\n"
            "heavy = [m for m in ('qc_mujoco.validation', 'qc_mujoco.paper', 'qc_mujoco.sweep', 'dask', 'matplotlib',\n"
            "                     'scipy.signal') if m in sys.modules]\n"
            "print(','.join(heavy), file=sys.stderr)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stderr.strip()
    assert out == ""


def test_subcommand_is_the_first_plain_token():
    assert cli._subcommand(["--version"]) is None
    assert cli._subcommand(["run", "--speed", "2"]) == "run"
    assert cli._subcommand(["nonsense"]) is None
