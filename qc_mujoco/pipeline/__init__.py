"""The run pipeline's shared layers (issue 16): for now the run cache.

- :mod:`qc_mujoco.pipeline.codec`: a run's frozen dataclasses to one ``.npz`` (the arrays
  and a JSON of the structure) and back into the same types, without pickle.
- :mod:`qc_mujoco.pipeline.cache`: a run's key (a SHA-256 of everything that determines
  its result) and the cache folder that stores one entry per key.
"""
