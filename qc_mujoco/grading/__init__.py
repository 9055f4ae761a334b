"""Grading: engine against reference (metrics, verdict, flights, findings, ride metrics).
numpy only: no engine, no files."""
