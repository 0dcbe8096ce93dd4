"""The full-load curve: steady points at full rack over the speed range."""
from __future__ import annotations

from engine_model.core.constants import RPM
from engine_model.fuel.fuel_pump import speed_factor
from engine_model.simulation.steady import check_operating_point


def full_load_curve(sim, speeds_rpm, log=None):
    """Steady points at full rack (the fuel pump's full-load delivery at each speed).

    Returns one row of performance figures per speed (SI-named keys with units,
    as :func:`.steady.performance`) plus ``converged``.
    """
    v = sim.parameters.value
    fuel_full = v("fuel_pump.map.fuel")[-1]
    rows = []
    for n in speeds_rpm:
        check_operating_point(sim.parameters, n)
        fuel = fuel_full * speed_factor(n * RPM, v("fuel_pump.reference_speed"))
        st = sim.steady(n, fuel=fuel, log=log)
        row = {k: float(val) for k, val in st.performance.items()}
        row["converged"] = st.converged
        rows.append(row)
    return rows


#: columns of full_load.csv
FULL_LOAD_COLUMNS = ["speed_rpm", "brake_torque_Nm", "brake_power_kW", "bmep_bar",
                     "bsfc_g_per_kWh", "air_fuel_ratio", "boost_pressure_ratio",
                     "turbocharger_speed_rpm", "p_max_bar", "exhaust_temperature_K",
                     "fuel_per_cylinder_mg"]
