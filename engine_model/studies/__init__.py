"""Studies built on the drivers: the friction comparison, the modelling-core demo."""
