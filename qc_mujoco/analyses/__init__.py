"""Analyses built on the run pipeline: validation matrix, the paper, studies, sweeps, and the
settings advice."""
