"""Engine parameter files: units, errors, schema, loading and overrides, consistency checks."""
