"""Standards measured against: iso8608 (road roughness, a seeded random road), iso2631 (Wk, comfort)."""
