"""Turbocharger: compressor and turbine maps as smooth CasADi functions.

* :mod:`~engine_model.turbo.map_model`: the analytic maps that generated the shipped
  tables (``python -m engine_model.turbo.map_model`` regenerates them).
* :mod:`~engine_model.turbo.maps`: readers for supplier-style map CSVs, the smooth
  interpolants with flagged extrapolation, and the plain machine functions
  :func:`compressor` and :func:`turbine` (floats or CasADi SX/MX).
"""
from engine_model.turbo.maps import (
    CompressorMap,
    CompressorResult,
    MapError,
    TurbineMap,
    TurbineResult,
    compressor,
    default_compressor_map,
    default_turbine_map,
    read_compressor_map,
    read_turbine_map,
    turbine,
)

__all__ = [
    "CompressorMap",
    "CompressorResult",
    "MapError",
    "TurbineMap",
    "TurbineResult",
    "compressor",
    "default_compressor_map",
    "default_turbine_map",
    "read_compressor_map",
    "read_turbine_map",
    "turbine",
]
