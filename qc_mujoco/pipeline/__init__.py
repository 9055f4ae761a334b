"""The run pipeline's shared layers: codec (frozen dataclasses to one ``.npz`` and back, no
pickle), cache (a run's or a task's key and the cache folder), executor (tasks here or on Dask)."""
