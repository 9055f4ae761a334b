"""Files and text: checked reads, atomic writes, parameter files, reports, JSON, number formatting."""
