"""The run pipeline's shared layers (issue 16): :mod:`~qc_mujoco.pipeline.codec` (frozen
dataclasses to one ``.npz`` and back, without pickle), :mod:`~qc_mujoco.pipeline.cache` (a run's
or a task's key and the cache folder), :mod:`~qc_mujoco.pipeline.executor` (tasks in this
process or on Dask, each result cached as it arrives)."""
