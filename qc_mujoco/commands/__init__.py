"""Subcommands of the qc-mujoco command line.

Each module here defines ``register(subparsers)``, which adds its parser and sets
``func=run`` on it; ``run(args) -> int`` returns the exit status.
"""
