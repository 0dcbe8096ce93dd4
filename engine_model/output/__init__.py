"""Output: writers (JSON, CSV, the per-degree trace) and figures."""
