"""Sweeps on Dask: spec files, runs on a cluster, a Parquet store that resumes, reports."""
