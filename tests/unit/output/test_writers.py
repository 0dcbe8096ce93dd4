"""JSON and CSV writers (engine_model.output.writers): rounding, non-finite values, rows."""
import csv
import json
import math

import numpy as np

from engine_model.output.writers import rounded, write_cycles_csv, write_json


def test_json_rounds_to_ten_significant_digits_and_keeps_it_valid(tmp_path):
    obj = {"b": 1139.8915512, "a": [math.nan, math.inf, 1.23456789e-7], "n": 3, "ok": True,
           "np": np.float64(2.0000001), "nested": {"x": 0.1 + 0.2}}
    path = write_json(obj, tmp_path / "s.json")
    text = path.read_text()
    back = json.loads(text)  # strict JSON: no NaN / Infinity literals
    assert "NaN" not in text and "Infinity" not in text
    assert back == {"a": ["nan", "inf", 1.23456789e-07], "b": 1139.891551, "n": 3, "ok": True,
                    "np": 2.0000001, "nested": {"x": 0.3}}
    assert text == json.dumps(back, indent=2, sort_keys=True) + "\n"
    assert rounded(1139.8915512, None) == 1139.8915512


def test_cycles_csv(tmp_path):
    rows = [{"cycle": 1, "speed_rpm": 1180.123456789, "flags": ""},
            {"cycle": 2, "speed_rpm": 1170.5, "flags": "compressor outside its map"}]
    write_cycles_csv(rows, tmp_path / "c.csv")
    back = list(csv.DictReader(open(tmp_path / "c.csv")))
    assert back[0] == {"cycle": "1", "speed_rpm": "1180.12346", "flags": ""}
    assert back[1]["flags"] == "compressor outside its map"
    write_cycles_csv([], tmp_path / "e.csv")
    assert (tmp_path / "e.csv").read_text() == ""
