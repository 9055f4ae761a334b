"""Shipped sweep studies: `settings` (which MuJoCo settings to trust) and `ev-retune`."""
