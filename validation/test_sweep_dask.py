"""`sweep_dask.py` on a LocalCluster gives the rows of `vehicle-body sweep` for the same spec.

A small spec (2 masses x 2 rolling resistances x one Monte Carlo draw of C_d, on the first 120 s
of UDDS) that has passes, failures (Cr = 0.31: the car cannot move) and findings (demand over
the traction limit). Both sides read the spec, draw the random parameter, drive the FMU and rate
the run independently; the rows must agree: same runs, cycles, seeds, verdicts and findings, and
every figure to 1e-9 relative.
"""
import csv
import json
import subprocess

import pytest

pytest.importorskip("distributed", reason="Dask distributed is not installed (requirements.txt)")

import sweep_dask  # noqa: E402

SPEC = {
    "step_s": 0.1,
    "cycles": ["udds120.csv"],
    "parameters": {"m": [1400, 1700], "Cr": [0.013, 0.31], "C_d": {"uniform": [0.28, 0.34]}},
    "seeds": [3],
}
TEXT = {"run", "cycle", "seed", "verdict", "findings"}


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def _same(a: str, b: str) -> bool:
    if a == "" or b == "":
        return a == b
    x, y = float(a), float(b)
    return x == y or abs(x - y) <= 1e-9 * max(abs(x), abs(y))


@pytest.fixture(scope="module")
def spec_path(udds120):
    path = udds120.parent / "spec.json"
    path.write_text(json.dumps(SPEC))
    return path


def test_dask_rows_equal_the_rust_sweep(spec_path, fmu_path, vehicle_body_bin, tmp_path):
    rust_csv, dask_csv = tmp_path / "rust.csv", tmp_path / "dask.csv"
    subprocess.run([str(vehicle_body_bin), "sweep", str(spec_path), "--fmu", fmu_path,
                    "--out", str(rust_csv), "--threads", "2"], check=True)
    summary = sweep_dask.sweep(spec_path, fmu_path, dask_csv, workers=2)
    rust, dask = _rows(rust_csv), _rows(dask_csv)
    assert list(rust[0]) == list(dask[0]), "same columns in the same order"
    assert len(rust) == len(dask) == summary["runs"] == 4
    for r, d in zip(rust, dask):
        for col in r:
            if col in TEXT:
                assert r[col] == d[col], f"run {r['run']}: {col} {r[col]!r} != {d[col]!r}"
            else:
                assert _same(r[col], d[col]), f"run {r['run']}: {col} {r[col]} != {d[col]}"
    verdicts = [r["verdict"] for r in rust]
    assert verdicts == ["pass", "pass", "fail", "fail"], "Cr = 0.31 holds the car still"
    assert any(r["findings"] == "traction" for r in rust), "demand over the limit is a finding"
    assert len({r["C_d"] for r in rust}) == 1, "one seed: one draw of C_d for every grid point"
    assert 0.28 <= float(rust[0]["C_d"]) < 0.34


def test_spec_expansion_matches_the_rust_order(spec_path):
    s = sweep_dask.read_spec(spec_path)
    assert s["names"] == ["C_d", "Cr", "m"], "alphabetical, as serde's BTreeMap"
    assert [v[1:] for _, v in s["vehicles"]] == [[0.013, 1400.0], [0.013, 1700.0],
                                                 [0.31, 1400.0], [0.31, 1700.0]]


def test_splitmix_matches_the_published_sequence():
    r = sweep_dask.SplitMix64(0)
    assert [r.next_u64() for _ in range(3)] == [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4,
                                                0x06C45D188009454F]


@pytest.mark.parametrize("bad,message", [
    ({"cycles": ["udds"], "parameters": {"m": []}}, "empty list"),
    ({"cycles": ["udds"], "parameters": {"m": {"uniform": [2, 1]}}, "seeds": [1]}, "below"),
    ({"cycles": ["udds"], "parameters": {"m": {"normal": [1, 1]}}}, 'give "seeds"'),
    ({"cycles": ["udds"], "seeds": [1]}, 'drop "seeds"'),
    ({"cycle": ["udds"]}, "unknown field"),
])
def test_bad_specs_are_refused_with_a_reason(tmp_path, bad, message):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(bad))
    with pytest.raises(sweep_dask.SpecError, match=message):
        sweep_dask.read_spec(p)


def test_an_unknown_parameter_gets_a_did_you_mean(fmu_path):
    with pytest.raises(sweep_dask.SpecError, match=r"parameter Cd: .*did you mean C_d\?"):
        sweep_dask.check_names(["m", "Cd"], fmu_path)
