"""Scenarios: what the car drives over (the Scenario, its Builder and the name -> builder
registry, terrain profiles, measured road files). Plain data and numpy; no engine."""
