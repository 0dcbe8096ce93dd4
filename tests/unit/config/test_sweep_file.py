"""Sweep files: the grid, explicit cases, and errors naming the file, the key and the value."""
import textwrap
from pathlib import Path

import pytest

from engine_model.config.sweep import load_sweep, value_text
from engine_model.parameters.errors import ConfigError

ROOT = Path(__file__).resolve().parents[3]
BASE = (ROOT / "scenarios" / "load_increase_10_75.toml").as_posix()


def _write(tmp_path, body, name="s.toml"):
    p = tmp_path / name
    p.write_text(f'scenario = "{BASE}"\n' + textwrap.dedent(body))
    return p


def test_grid_is_the_cartesian_product_in_file_order_then_the_explicit_cases(tmp_path):
    sw = load_sweep(_write(tmp_path, """
        [base]
        "run.cycles" = 2
        [grid]
        "friction.oil.temperature" = ["40 degC", { value = 80, unit = "degC" }]
        load_change.final_load_fraction = [0.5, 0.75, 1.0]
        [[cases]]
        name = "detailed"
        set = { "models.friction" = "detailed" }
        """))
    assert sw.axes == {"friction.oil.temperature": ["40 degC", "80 degC"],
                       "load_change.final_load_fraction": ["0.5", "0.75", "1.0"]}
    assert len(sw.cases) == 7
    first, last_grid, explicit = sw.cases[0], sw.cases[5], sw.cases[6]
    assert first.sets == ("run.cycles=2", "friction.oil.temperature=40 degC",
                          "load_change.final_load_fraction=0.5")
    assert last_grid.point == {"friction.oil.temperature": "80 degC",
                               "load_change.final_load_fraction": "1.0"}
    assert explicit.name == "detailed" and explicit.sets[-1] == "models.friction=detailed"
    assert sw.variables == ["friction.oil.temperature", "load_change.final_load_fraction",
                            "models.friction"]
    # a case's scenario carries its changes (SI inside)
    sc = sw.case_scenario(sw.cases[4])
    assert sc.parameters.value("friction.oil.temperature") == pytest.approx(353.15)
    assert sc.load_change.final_load_fraction == 0.75 and sc.run.cycles == 2


def test_value_texts():
    assert value_text(0.5) == "0.5" and value_text(3) == "3" and value_text(True) == "true"
    assert value_text({"value": 40, "unit": "degC"}) == "40 degC"
    assert value_text(["csv", "png"]) == '["csv", "png"]'
    assert value_text({"x": 1}) is None


@pytest.mark.parametrize("body, words", [
    ('[grid]\n"friction.oil.temprature" = [300.0]\n',
     ["grid.friction.oil.temprature", "unknown path", "friction.oil.temperature"]),
    ('[grid]\n"friction.oil.temperature" = 300.0\n',
     ["grid.friction.oil.temperature", "300", "non-empty array"]),
    ('[grid]\n"friction.oil.temperature" = []\n', ["grid.friction.oil.temperature", "array"]),
    ('[base]\n"run.cycles" = 0\n[grid]\n"run.initial_load_fraction" = [0.1]\n',
     ["[base]", "run.cycles", "0", "outside the allowed range"]),
    ('[grids]\n"run.cycles" = [1]\n', ["unknown key 'grids'", "grid"]),
    ('[[cases]]\nname = "a b"\nset = { "run.cycles" = 2 }\n', ["cases[1].name", "a b"]),
    ('[[cases]]\nname = "a"\nset = { "run.cycles" = 2 }\n[[cases]]\nname = "a"\n'
     'set = { "run.cycles" = 3 }\n', ["two cases", "a"]),
    ('[[cases]]\nsett = { "run.cycles" = 2 }\n', ["cases[1].sett"]),
    ('description = "nothing to run"\n', ["no cases"]),
])
def test_bad_sweep_files_name_file_key_and_value(tmp_path, body, words):
    with pytest.raises(ConfigError) as exc:
        load_sweep(_write(tmp_path, body, name="bad_sweep.toml"))
    msg = str(exc.value)
    assert "bad_sweep.toml" in msg
    for w in words:
        assert w in msg, f"{w!r} not in {msg!r}"


def test_missing_or_bad_scenario(tmp_path):
    p = tmp_path / "nosc.toml"
    p.write_text('[grid]\n"run.cycles" = [1]\n')
    with pytest.raises(ConfigError, match="missing key 'scenario'"):
        load_sweep(p)
    p.write_text('scenario = "nowhere.toml"\n[grid]\n"run.cycles" = [1]\n')
    with pytest.raises(ConfigError, match="scenario = 'nowhere.toml'|scenario = \"nowhere.toml\""):
        load_sweep(p)


def test_shipped_sweeps_load():
    for name in ("oil_temperature", "oil_load_inertia", "smoke"):
        sw = load_sweep(ROOT / "scenarios" / "sweeps" / f"{name}.toml")
        assert sw.cases
    oil = load_sweep(ROOT / "scenarios" / "sweeps" / "oil_temperature.toml")
    temps = [oil.case_scenario(c).parameters.value("friction.oil.temperature") - 273.15
             for c in oil.cases]
    assert temps == pytest.approx([40, 60, 80, 100, 120])
    assert len(load_sweep(ROOT / "scenarios" / "sweeps" / "oil_load_inertia.toml").cases) == 9


def test_command_line_sets_apply_to_every_case_last_and_are_checked(tmp_path):
    sw = load_sweep(ROOT / "scenarios" / "sweeps" / "smoke.toml").with_sets(["run.cycles=3"])
    assert all(c.sets[-1] == "run.cycles=3" for c in sw.cases)
    assert sw.case_scenario(sw.cases[0]).run.cycles == 3
    with pytest.raises(ConfigError, match="--set.*run.cycles = -1"):
        sw.with_sets(["run.cycles=-1"])
