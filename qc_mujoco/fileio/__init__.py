"""Files and text: input files, parameter files, atomic writes, report folders, JSON, number
formatting, progress bars, resource estimates."""
