"""Standards the testbed measures against: iso8608 (road roughness classes, a seeded random road)
and iso2631 (ISO 2631-1 whole-body vibration: Wk weighting, a_w, crest factor, VDV, comfort)."""
