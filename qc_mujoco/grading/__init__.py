"""Grading, numpy only: engine against reference (metrics, verdict, flights, findings, ride metrics)."""
