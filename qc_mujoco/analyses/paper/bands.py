"""The paper's ride-comfort bands (its Bode-plot section) and which one a frequency lies in."""

from __future__ import annotations

import math

# The paper's ride-comfort bands [Hz]: (name, lower, upper), each [lower, upper).
PAPER_BANDS_HZ = (
    ("comfortable", 1.0, 1.5), ("harsh", 2.0, 5.0), ("abdominal injuries", 5.0, 7.0),
    ("spinal injuries", 7.0, 18.0), ("head and neck", 18.0, math.inf),
)
COMFORT_BAND_HZ = (PAPER_BANDS_HZ[0][1], PAPER_BANDS_HZ[0][2])  # the band its Bode claims are about
# The range of the bands it names with an upper limit: 1-18 Hz.
NAMED_RANGE_HZ = (PAPER_BANDS_HZ[0][1], PAPER_BANDS_HZ[-1][1])


def paper_band(freq_hz: float) -> str:
    """The paper's comfort band a frequency [Hz] lies in, "below 1 Hz" or "between bands"."""
    for name, lo, hi in PAPER_BANDS_HZ:
        if lo <= freq_hz < hi:
            return name
    return f"below {PAPER_BANDS_HZ[0][1]:g} Hz" if freq_hz < PAPER_BANDS_HZ[0][1] else "between bands"


def band_text(lo: float, hi: float) -> str:
    """A band in words: "1-1.5 Hz", or "> 18 Hz" when open above."""
    return f"{lo:g}-{hi:g} Hz" if math.isfinite(hi) else f"> {lo:g} Hz"
