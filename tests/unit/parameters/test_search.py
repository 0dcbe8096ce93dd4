"""ParameterSet.search: rows of the parameters whose name or meaning matches."""
from __future__ import annotations

import pytest

from engine_model.parameters import Row, default_parameter_set


@pytest.fixture(scope="module")
def ps():
    return default_parameter_set()


def test_substring_matches_name_or_meaning_case_insensitively(ps):
    rows = ps.search("HEATING VALUE")
    assert [r.name for r in rows] == ["combustion.lhv"]
    r = rows[0]
    assert isinstance(r, Row)
    assert (r.value, r.unit, r.bounds, r.grade) == (42.5e6, "J/kg", (30e6, 50e6), "P")
    assert r.meaning == ps["combustion.lhv"].meaning
    assert [r.name for r in ps.search("heating value", meaning=False)] == []


def test_glob_matches_in_file_order(ps):
    names = [r.name for r in ps.search("friction.chen_flynn.*")]
    assert names == ["friction.chen_flynn.alpha", "friction.chen_flynn.beta",
                     "friction.chen_flynn.gamma"]
    assert [r.name for r in ps.search("*.LHV")] == ["combustion.lhv"]
    assert ps.search("no such parameter anywhere") == []


def test_file_keys_and_text_rendering(ps):
    (row,) = ps.search("turbocharger.maps.compressor")
    assert row.unit == "file" and row.bounds is None and row.value.endswith("compressor.csv")
    text = ps.format_table(ps.search("inertia"))
    lines = text.splitlines()
    assert lines[0].split() == ["name", "value", "unit", "bounds", "grade", "meaning"]
    assert len(lines) == 1 + len(ps.search("inertia")) and "crankshaft.total_inertia" in text
