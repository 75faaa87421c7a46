"""`validation/run_cycles.py` as a user runs it: verdicts, findings, exit status, --json, plots;
and the same verdicts as `vehicle-body verify` on the same FMU."""
import functools
import json
import subprocess
import sys
from pathlib import Path

import pytest

import vehicle as V

SCRIPT = Path(__file__).resolve().parent / "run_cycles.py"
HERE = Path(__file__).resolve().parent


@pytest.fixture(scope="module")
def run_cycles(fmu_path, tmp_path_factory):
    """run_cycles.main(ARGS) in-process once per argument list (cached):
    (exit status, printed text, the --json document)."""
    import run_cycles as rc

    if V.CYCLES_DIR is None:
        pytest.skip("the drive cycles are not here: copy the repo's cycles/ next to validation/ "
                    "or set VEHICLE_BODY_CYCLES")

    @functools.lru_cache(maxsize=None)
    def run(*args):
        out = tmp_path_factory.mktemp("run_cycles")
        import contextlib
        import io

        buf = io.StringIO()
        with contextlib.redirect_stdout(buf):
            status = rc.main([fmu_path, "--out", str(out), "--json", str(out / "s.json"),
                              *args])
        doc = json.loads((out / "s.json").read_text()) if (out / "s.json").exists() else None
        return status, buf.getvalue(), doc, out

    return run


def test_the_three_cycles_pass_with_one_finding_on_udds(run_cycles):
    status, text, doc, out = run_cycles()
    assert status == 0, text
    lines = text.splitlines()
    assert V.TABLE_HEADER in lines
    rows = {line.split()[0]: line.split() for line in lines
            if line.split() and line.split()[0] in V.CYCLES and len(line.split()) == 11}
    assert set(rows) == set(V.CYCLES), text
    for name, cols in rows.items():
        assert cols[-1] == "pass", text
        assert int(cols[7]) == 0, "no EPA violations"
        png = out / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert png.stat().st_size > 20_000, "a plot with content"
    assert "limit_exceeded: demand peak traction 2501.3 N exceeds the 2500.0 N limit by 1.3 N " \
           "at t = 455 s" in text, text
    assert doc["pass"] is True and doc["strict"] is False
    assert [f["limit"] for f in doc["cycles"]["udds"]["findings"]] == ["traction"]
    assert doc["cycles"]["hwfet"]["findings"] == [] == doc["cycles"]["wltc_class2"]["findings"]


def test_strict_fails_udds(run_cycles):
    status, text, doc, _ = run_cycles("--strict")
    assert status == 1, text
    assert "udds         FAIL: --strict: demand peak traction 2501.3 N" in text, text
    assert [doc["cycles"][c]["verdict"] for c in V.CYCLES] == ["fail", "pass", "pass"]


def test_the_printed_cr_cannot_drive(run_cycles):
    status, text, doc, _ = run_cycles("--set", "Cr=0.31", "--cycle", "hwfet")
    assert status == 1, text
    reasons = " ".join(doc["cycles"]["hwfet"]["reasons"])
    assert "cannot drive" in reasons and "4635 N" in reasons, reasons
    assert "outside the EPA tolerance" in reasons, reasons
    assert doc["parameters"]["Cr"] == 0.31


def test_bad_input_exits_2(fmu_path, tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,speed_kmh\n0,0\n1,abc\n")
    for args in (["--cycle", str(bad)], ["--set", "Crr=1"], ["--set", "m=heavy"],
                 ["--cycle", "ftp75"]):
        res = subprocess.run([sys.executable, str(SCRIPT), fmu_path, "--out", str(tmp_path),
                              *args], capture_output=True, text=True, timeout=300)
        assert res.returncode == 2, (args, res.stdout, res.stderr)
        assert "error:" in res.stderr or "usage:" in res.stderr, res.stderr
    res = subprocess.run([sys.executable, str(SCRIPT), str(tmp_path / "none.fmu")],
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "is not a file" in res.stderr


@pytest.mark.parametrize("args", [(), ("--strict",), ("--set", "Cr=0.31", "--cycle", "hwfet")],
                         ids=["defaults", "strict", "Cr=0.31"])
def test_the_same_verdicts_as_verify(run_cycles, verify_run, args):
    """Both judge the same FMU the same way, each with its own closed loop; --json agrees with
    summary.json on the verdicts, the findings and the demand peaks (0.01 N)."""
    status, text, doc, _ = run_cycles(*args)
    v_status, summary, v_text = verify_run("--step", "0.1", *args)
    assert status == v_status, text + v_text
    assert doc["schema_version"] == summary["schema_version"]
    assert doc["pass"] == summary["pass"] and doc["strict"] == summary["strict"]
    assert doc["fmu"]["sha256"] == summary["fmu"]["sha256"]
    assert doc["fmu"]["platforms"] == summary["fmu"]["platforms"]
    assert set(doc["cycles"]) == set(summary["cycles"])
    for name, ours in doc["cycles"].items():
        theirs = summary["cycles"][name]
        assert ours["verdict"] == theirs["verdict"], name
        assert len(ours["reasons"]) > 0 if theirs["reasons"] else not ours["reasons"], name
        assert [(f["kind"], f["limit"]) for f in ours["findings"]] == \
               [(f["kind"], f["limit"]) for f in theirs["findings"]], name
        for a, b in zip(ours["findings"], theirs["findings"]):
            for key in ("by_N", "by_W", "peak_N", "peak_W"):
                assert (key in a) == (key in b)
                if key in a:
                    assert a[key] == pytest.approx(b[key], abs=0.01), (name, key)
            assert a["t_s"] == b["t_s"]
        for key, value in ours["demand"].items():
            assert value == pytest.approx(theirs["demand"][key], abs=0.01), (name, key)
    for name, value in doc["parameters"].items():
        assert value == summary["parameters"][name], name
