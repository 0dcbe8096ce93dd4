"""Calibration of the model's constants from steady-state test-bed data (issue 14).

This layer sits above :mod:`engine_model.analysis` and below :mod:`engine_model.output`: it
may use the simulation and analysis layers to evaluate operating points, and the output layer,
the studies and the CLI may use it.  :mod:`.testbed_data` reads and writes the test-bed data
format (one CSV row per operating point, units in the column headers, docs/testbed-data.md)
and :mod:`.pressure_trace` reads and prepares per-point cylinder-pressure traces and derives
their peak pressure and imep; both convert to SI once, on reading, and report what is missing
rather than fill it in.
"""
