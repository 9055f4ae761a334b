from qc_mujoco.cli import entry

raise SystemExit(entry())
