"""The model choices of an engine, checked once where their allowed values are gathered.

A :class:`ModelOptions` says which sub-model fills each replaceable slot of the
engine (the Modelica Standard Library's *replaceable* models; PyBaMM's model
``options``).  It is validated when it is made, stored on the built model, and
the assembly picks its sub-models from it, so drivers never pass the choices
on as loose strings.

The allowed values are defined by the component package that implements them
(``friction.FRICTION_MODELS``, ``crank.crankshaft.MODELS``,
``crank.connecting_rod.ROD_MODELS``, ``fuel.FUEL_SYSTEMS``) and gathered here;
nothing else lists them.
"""
from __future__ import annotations

import difflib
from dataclasses import asdict, dataclass, fields

from engine_model.crank.connecting_rod import ROD_MODELS
from engine_model.crank.crankshaft import MODELS as CRANKSHAFT_MODELS
from engine_model.friction import FRICTION_MODELS
from engine_model.fuel import FUEL_SYSTEMS, FUEL_SYSTEMS_NOT_BUILT
from engine_model.governor.governor import GOVERNOR_MODELS

#: option -> allowed values (the first is the default)
ALLOWED = {
    "friction": FRICTION_MODELS,
    "crankshaft": CRANKSHAFT_MODELS,
    "connecting_rod": ROD_MODELS,
    "fuel_system": FUEL_SYSTEMS,
    "governor": GOVERNOR_MODELS,
}
#: option -> value -> why it is refused (named by the paper, not built)
NOT_BUILT = {"fuel_system": FUEL_SYSTEMS_NOT_BUILT}
#: what each option chooses, for error messages and ``engine-model params``
MEANING = {
    "friction": "friction model: Chen-Flynn mean fmep (Eq. 30-31) or Taraza's detailed "
                "per-cylinder model (Eq. 11-26)",
    "crankshaft": "crankshaft: rigid (total inertia), two_mass (Eq. 27a/b) or chain "
                  "(a throw per cylinder)",
    "connecting_rod": "connecting rod: lumped two-mass rod or rigid body (Appendix A)",
    "fuel_system": "fuel system: the pump's delivery map, or the detailed pump-line-nozzle "
                   "system of each cylinder integrated per injection (transient only; the "
                   "steady state stays on the map)",
    "governor": "governor: the flyweight sleeve alone (the rack free up to the fixed "
                "full-load stop) or with a boost-dependent full-load stop (boost_limited)",
    "cylinders_active": "cylinders modelled and firing, 1 .. engine.cylinders "
                        "(1: the paper's single-cylinder version)",
}


class OptionError(ValueError):
    """A model option with a value that is not offered; the message names option and value."""


def _suggest(value, allowed):
    close = difflib.get_close_matches(str(value), [str(a) for a in allowed], n=1, cutoff=0.5)
    return f"; did you mean '{close[0]}'?" if close else ""


@dataclass(frozen=True)
class ModelOptions:
    """Which sub-models the engine is built from (validated on creation)."""

    friction: str = FRICTION_MODELS[0]
    crankshaft: str = CRANKSHAFT_MODELS[0]
    connecting_rod: str = ROD_MODELS[0]
    fuel_system: str = FUEL_SYSTEMS[0]
    governor: str = GOVERNOR_MODELS[0]
    cylinders_active: int = 6

    def __post_init__(self):
        for key, allowed in ALLOWED.items():
            value = getattr(self, key)
            if value in allowed:
                continue
            why = NOT_BUILT.get(key, {}).get(value)
            if why:
                raise OptionError(f"models.{key} = {value!r}: {why}")
            raise OptionError(f"models.{key} = {value!r} is not an option (choose one of: "
                              f"{', '.join(allowed)}){_suggest(value, allowed)}")
        n = self.cylinders_active
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise OptionError(f"models.cylinders_active = {n!r}: must be a whole number >= 1")

    @classmethod
    def from_mapping(cls, mapping, where="models"):
        """Options from a mapping of option -> value; an unknown option names the closest one."""
        names = [f.name for f in fields(cls)]
        for key in mapping:
            if key not in names:
                raise OptionError(f"{where}.{key} is not a model option (options: "
                                  f"{', '.join(names)}){_suggest(key, names)}")
        return cls(**dict(mapping))

    def replace(self, **changes):
        """A copy with some options changed (validated like a new one)."""
        return type(self).from_mapping({**asdict(self), **changes})

    def as_dict(self):
        return asdict(self)

    def check_against(self, params):
        """Check the options that depend on the engine's parameter file."""
        n_cyl = int(params.value("engine.cylinders"))
        if not 1 <= self.cylinders_active <= n_cyl:
            raise OptionError(f"models.cylinders_active = {self.cylinders_active}: must be "
                              f"between 1 and engine.cylinders = {n_cyl}")
