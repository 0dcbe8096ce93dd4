"""Governor: the speed governor moving the fuel-pump rack (components only)."""
