"""The run pipeline's shared layers (issue 16): the run cache and the task executor.

- :mod:`qc_mujoco.pipeline.codec`: frozen dataclasses of qc_mujoco and linear_ref (a run's,
  a task's results) to one ``.npz`` (the arrays and a JSON of the structure) and back into
  the same types, without pickle.
- :mod:`qc_mujoco.pipeline.cache`: a run's or a task's key (a SHA-256 of everything that
  determines its result) and the cache folder that stores one entry per key.
- :mod:`qc_mujoco.pipeline.executor`: tasks (a function by name and its arguments) run in
  this process or on Dask, each result cached as it arrives (validate and paper resume).
"""
