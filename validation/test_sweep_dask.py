"""`sweep_dask.py` on a LocalCluster writes the file `vehicle-body sweep` writes, byte for byte.

The Dask tasks run the Rust sweep engine on their shares of the runs, so the two files must be
equal as bytes (`cmp`), on a spec that mixes every cycle form the Rust side reads (a grade in
%, as a fraction and as an elevation profile; mph; 10 Hz; EPA's text schedule with its title
line, tab-separated), a constant theta (which adds to the graded cycles' grade), every
parameter of the FMU set, a grid, a Monte Carlo draw, and runs that pass, fail and have
findings.
"""
import csv
import json
import subprocess

import pytest

pytest.importorskip("distributed", reason="Dask distributed is not installed (requirements.txt)")

import sweep_dask  # noqa: E402
import vehicle as V  # noqa: E402


def _udds(n):
    """UDDS's first n samples: (time_s, speed_kmh, speed_mph)."""
    with open(V.CYCLES_DIR / "udds.csv", newline="") as f:
        return [(r["time_s"], r["speed_kmh"], r["speed_mph"]) for r in csv.DictReader(f)][:n]


@pytest.fixture(scope="module")
def mixed_spec(tmp_path_factory):
    d = tmp_path_factory.mktemp("mixed")
    rows = _udds(100)
    grade = [f"{2.0 * ((i // 20) % 3 - 1):g}" for i in range(len(rows))]
    (d / "mph.csv").write_text("time_s,speed_mph\n" + "".join(f"{t},{m}\n" for t, _, m in rows))
    (d / "pct.csv").write_text("time_s,speed_kmh,grade_pct\n"
                               + "".join(f"{t},{k},{g}\n" for (t, k, _), g in zip(rows, grade)))
    (d / "frac.csv").write_text("time_s,speed_kmh,grade\n" + "".join(
        f"{t},{k},{float(g) / 100}\n" for (t, k, _), g in zip(rows, grade)))
    elevation = [f"{0.02 * i:.2f}" for i in range(len(rows))]
    # Elevation may only change while moving: hold it while the schedule stands.
    e, held = 0.0, []
    for (t, k, _), x in zip(rows, elevation):
        if float(k) > 0:
            e = float(x)
        held.append(f"{e:g}")
    (d / "elev.csv").write_text("time_s,speed_kmh,elevation_m\n" + "".join(
        f"{t},{k},{x}\n" for (t, k, _), x in zip(rows, held)))
    # 10 Hz: the 1 Hz schedule's interpolant at every 0.1 s.
    ten = ["time_s,speed_kmh"]
    for i in range(len(rows) - 1):
        (t0, v0, _), (_, v1, _) = rows[i], rows[i + 1]
        for j in range(10):
            ten.append(f"{float(t0) + j / 10:.1f},{float(v0) + (float(v1) - float(v0)) * j / 10:.7f}")
    (d / "tenhz.csv").write_text("\n".join(ten) + "\n")
    (d / "uddsepa.txt").write_text("EPA Urban Dynamometer Driving Schedule\nTest Time, secs\t"
                                   "Target, mph\n" + "".join(f"{t}\t{m}\n" for t, _, m in rows))
    spec = {
        "step_s": 0.1,
        "cycles": ["mph.csv", "pct.csv", "frac.csv", "elev.csv", "tenhz.csv", "uddsepa.txt"],
        "parameters": {
            "m": [1300, 1700], "Cr": {"uniform": [0.01, 0.02]}, "g": 9.81, "rho_a": 1.2,
            "A_f": 2.2, "C_d": 0.3, "v0": 0, "x0": 5, "F_traction_max": 2400,
            "F_brake_max": 7000, "P_traction_max": 90000, "clip_to_limits": 1, "m_rot": 40,
            "F1": 3, "theta": 0.01,
        },
        "seeds": [7, 8],
    }
    path = d / "spec.json"
    path.write_text(json.dumps(spec))
    return path


def test_dask_file_is_the_rust_sweeps_byte_for_byte(mixed_spec, fmu_path, vehicle_body_bin,
                                                     tmp_path, capsys):
    rust_csv, dask_csv = tmp_path / "rust.csv", tmp_path / "dask.csv"
    subprocess.run([str(vehicle_body_bin), "sweep", str(mixed_spec), "--fmu", fmu_path,
                    "--out", str(rust_csv), "--threads", "2"], check=True)
    summary = sweep_dask.sweep(mixed_spec, fmu_path, dask_csv, workers=2, chunk=5,
                               binary=vehicle_body_bin)
    assert subprocess.run(["cmp", str(rust_csv), str(dask_csv)]).returncode == 0, \
        "the two files differ"
    rows = list(csv.DictReader(open(dask_csv, newline="")))
    assert len(rows) == summary["runs"] == 2 * 2 * 6
    assert summary["shares"] == 5, "24 runs in shares of 5"
    err = capsys.readouterr().err
    assert err.count("sweep_dask: runs ") == 5, "a line per finished share"
    assert "theta adds to the cycle's own grade" in err, "the Rust sweep's note, once"
    # The grade took effect: the same road as % and as a fraction gives the same rows, and not
    # the level mph cycle's (same schedule, the constant theta alone).
    assert {r["cycle"] for r in rows} == {"mph", "pct", "frac", "elev", "tenhz", "uddsepa"}

    def col(cycle, c):
        return [r[c] for r in rows if r["cycle"] == cycle]

    assert col("pct", "traction_Wh_per_km") == col("frac", "traction_Wh_per_km")
    assert col("pct", "traction_Wh_per_km") != col("mph", "traction_Wh_per_km")
    assert col("mph", "demand_peak_traction_N") == col("uddsepa", "demand_peak_traction_N")


def test_a_spec_the_rust_sweep_refuses_is_refused_with_its_message(tmp_path, fmu_path,
                                                                  vehicle_body_bin):
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"cycles": ["udds"], "parameters": {"Cd": 0.3}}))
    with pytest.raises(sweep_dask.SweepError, match=r"parameter Cd: .*did you mean \"C_d\"\?"):
        sweep_dask.sweep(p, fmu_path, tmp_path / "x.csv", workers=1, binary=vehicle_body_bin)
    p.write_text(json.dumps({"cycles": ["uds"]}))
    with pytest.raises(sweep_dask.SweepError, match=r"cycles: \"uds\" is no built-in cycle .*did you mean \"udds\"\?"):
        sweep_dask.sweep(p, fmu_path, tmp_path / "x.csv", workers=1, binary=vehicle_body_bin)
