"""Shipped sweep studies, each a TOML file in this package and a module of its analysis:

  settings   which MuJoCo settings (integrator, timestep, tread contact, terrain geometry)
             can be trusted, at what cost (settings_study)
  ev-retune  the suspension that gives the in-wheel-motor EV back the ICE's ride, road
             holding and working space (ev_retune)

``qc-mujoco study NAME --out DIR [--quick]``.
"""

STUDIES = {
    "settings": "qc_mujoco.analyses.studies.settings_study",
    "ev-retune": "qc_mujoco.analyses.studies.ev_retune",
}

__all__ = ["STUDIES"]
