"""Standards the testbed measures against, one module each.

  iso8608  road roughness classes (displacement PSD) and a seeded random road generator
  iso2631  ISO 2631-1 whole-body vibration: Wk weighting, a_w, crest factor, VDV, comfort
"""
