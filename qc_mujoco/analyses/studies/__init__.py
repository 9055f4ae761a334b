"""Shipped studies, ``qc-mujoco study NAME --out DIR [--quick]``: name -> the module of its
analysis (each with its TOML file in this package)."""

STUDIES = {
    "settings": "qc_mujoco.analyses.studies.settings_study",
    "ev-retune": "qc_mujoco.analyses.studies.ev_retune",
    "engines": "qc_mujoco.analyses.studies.engines",
}

__all__ = ["STUDIES"]
