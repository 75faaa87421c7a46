"""`vehicle-body sweep --out NAME.parquet` (the `parquet` feature, which scripts/test builds):
pyarrow, the reference reader, reads the file back as the CSV of the same sweep, value for value,
with the columns typed (unsigned integers, doubles, UTF-8 text) and nulls where the CSV has an
empty field.
"""
import csv
import json
import subprocess

import pytest

pq = pytest.importorskip("pyarrow.parquet", reason="pyarrow is not installed (requirements.txt)")
import pyarrow as pa  # noqa: E402

#: A grid without seeds (the seed column is null in every row), passes and failures (Cr = 0.31).
SPEC = {
    "step_s": 0.1,
    "cycles": ["udds120.csv"],
    "parameters": {"m": [1400, 1700], "Cr": [0.013, 0.31]},
}
INTEGERS = {"run", "seed", "epa_violations"}
TEXT = {"cycle", "verdict", "findings"}


def _sweep(bin_, spec, fmu, out):
    return subprocess.run([str(bin_), "sweep", str(spec), "--fmu", fmu, "--out", str(out),
                           "--threads", "2"], capture_output=True, text=True)


def test_parquet_rows_equal_the_csv_rows(udds120, fmu_path, vehicle_body_bin, tmp_path):
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**SPEC, "cycles": [str(udds120)]}))
    csv_path, pq_path = tmp_path / "rows.csv", tmp_path / "rows.parquet"
    for out in (csv_path, pq_path):
        res = _sweep(vehicle_body_bin, spec, fmu_path, out)
        assert res.returncode == 0, res.stderr
    with open(csv_path, newline="") as f:
        rows = list(csv.DictReader(f))
    table = pq.read_table(pq_path)
    assert table.column_names == list(rows[0]), "the CSV's columns, in its order"
    assert table.num_rows == len(rows) == 4
    for name in table.column_names:
        t = table.schema.field(name).type
        if name in INTEGERS:
            assert t == pa.uint64(), (name, t)
        elif name in TEXT:
            assert t == pa.string(), (name, t)
        else:
            assert t == pa.float64(), (name, t)
    got = table.to_pylist()
    for r, g in zip(rows, got):
        for name, text in r.items():
            value = g[name]
            if text == "":
                assert value is None or (name in TEXT and value == ""), (r["run"], name, value)
            elif name in TEXT:
                assert value == text, (r["run"], name)
            elif name in INTEGERS:
                assert value == int(text), (r["run"], name)
            else:
                # The CSV's shortest round-trip text is the exact double.
                assert value == float(text), (r["run"], name, value, text)
    assert [g["seed"] for g in got] == [None] * 4, "no seeds in the spec"
    assert [g["verdict"] for g in got] == ["pass", "pass", "fail", "fail"]
    assert all(g["traction_Wh_per_km"] is not None for g in got), "the FMU has E_traction"
