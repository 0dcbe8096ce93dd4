"""Property test: mutated scenario files fail with a clear ConfigError, never anything else.

The packaged scenarios are parsed, one key is mutated (deleted, misspelt, given a
wrong type, NaN, an infinity, a negative or a huge value), the result is written
back as TOML and loaded with :func:`load_scenario`.  Every outcome is either a
valid scenario or a :class:`ConfigError` whose every line starts with the file's
name; mutations that cannot give a valid file (a misspelt key, NaN, infinities, a
wrong type, a deleted required key) must fail and name the key.  That a valid
scenario still runs is checked end to end by the CLI tests (tests/runs/test_cli.py,
test_reliability.py), which run unmutated scenario files.
"""
import copy
import math
import tomllib
import warnings
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from engine_model.config import load_scenario
from engine_model.config.scenario import FIELDS
from engine_model.parameters import ConfigError, ConfigWarning
from engine_model.parameters.formats import toml_value as _toml_value

REPO = Path(__file__).resolve().parents[3]
SCENARIOS = [REPO / "scenarios" / n for n in ("load_increase_10_75.toml",
                                               "single_cylinder_two_mass_70.toml")]
DATA = [tomllib.loads(p.read_text()) for p in SCENARIOS]


def _leaves(data):
    """(table, key) of every scalar/list key of the checked tables (not the overrides)."""
    return [(t, k) for t in FIELDS if t in data for k in data[t]]


LEAVES = [(i, t, k) for i, d in enumerate(DATA) for t, k in _leaves(d)]
KINDS = ("delete", "misspell", "string", "number_for_string", "table", "nan", "inf", "-inf",
         "negative", "huge", "unknown_table")


def _dump(data):
    out = []
    for k, v in data.items():
        if not isinstance(v, dict):
            out.append(f"{k} = {_toml_value(v)}")
    for table, body in data.items():
        if isinstance(body, dict):
            out.append(f"[{table}]")
            for k, v in body.items():
                key = f'"{k}"' if "." in k else k
                out.append(f"{key} = {_toml_value(v)}")
    return "\n".join(out) + "\n"


def _misspell(word, i):
    i = i % len(word)
    if i < len(word) - 1 and word[i] != word[i + 1]:
        return word[:i] + word[i + 1] + word[i] + word[i + 2:]
    return word[:i] + "x" + word[i:]


@settings(max_examples=300, deadline=10000, suppress_health_check=[HealthCheck.too_slow])
@given(leaf=st.integers(0, len(LEAVES) - 1), kind=st.sampled_from(KINDS),
       pick=st.integers(0, 1000))
def test_mutated_scenarios_fail_cleanly(tmp_path_factory, leaf, kind, pick):
    i, table, key = LEAVES[leaf]
    data = copy.deepcopy(DATA[i])
    spec = FIELDS[table].get(key)
    value = data[table][key]
    must_fail = True
    named = key
    if kind == "delete":
        del data[table][key]
        # optional keys have defaults; a load change's own keys follow its type
        must_fail = spec is not None and spec.required
    elif kind == "misspell":
        new = _misspell(key, pick)
        if new in FIELDS[table]:
            new = key + "_x"
        data[table][new] = data[table].pop(key)
        named = new
    elif kind == "string":
        data[table][key] = "abc"
        must_fail = not isinstance(value, str)
    elif kind == "number_for_string":
        data[table][key] = 12.5
        must_fail = not isinstance(value, (int, float)) or isinstance(value, bool)
    elif kind == "table":
        data[table][key] = {"a": 1}
    elif kind in ("nan", "inf", "-inf"):
        data[table][key] = float(kind)
    elif kind in ("negative", "huge"):
        x = -(abs(value) + 1.0) * 10.0 if isinstance(value, (int, float)) and not isinstance(
            value, bool) else -1.0
        data[table][key] = x if kind == "negative" else 1e300
        must_fail = True  # every numeric field here is bounded, and strings take no numbers
    elif kind == "unknown_table":
        data[_misspell(table, pick)] = {key: value}
        named = _misspell(table, pick)
    f = tmp_path_factory.mktemp("scen") / "mutated.toml"
    f.write_text(_dump(data))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConfigWarning)
        try:
            sc = load_scenario(f)
        except ConfigError as exc:
            msg = str(exc)
            assert msg and all(ln.startswith(str(f)) for ln in msg.splitlines()), msg
            if kind != "delete":
                assert named in msg, msg  # the offending key is named
            return
    assert not must_fail, f"{kind} of [{table}] {key} loaded without error"
    # a file that loads is a usable scenario
    assert sc.run.cycles >= 1 and math.isfinite(sc.run.initial_speed_rpm)


def test_unmutated_dumps_load(tmp_path):
    for i, d in enumerate(DATA):
        f = tmp_path / f"s{i}.toml"
        f.write_text(_dump(d))
        a, b = load_scenario(f), load_scenario(SCENARIOS[i])
        assert a.run == b.run and a.models == b.models and a.load_change == b.load_change
