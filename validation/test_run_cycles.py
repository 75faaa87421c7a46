"""`validation/run_cycles.py` as a user runs it: exit status, table, plots."""
import subprocess
import sys
from pathlib import Path

import vehicle as V

SCRIPT = Path(__file__).resolve().parent / "run_cycles.py"


def test_run_cycles_script_passes_and_writes_the_table_and_plots(fmu_path, tmp_path):
    out = tmp_path / "plots"
    res = subprocess.run([sys.executable, str(SCRIPT), fmu_path, "--out", str(out),
                          "--step", "0.1"], capture_output=True, text=True, timeout=300,
                         cwd=tmp_path)
    assert res.returncode == 0, res.stdout + res.stderr
    lines = res.stdout.splitlines()
    assert V.TABLE_HEADER in lines
    rows = {line.split()[0]: line.split() for line in lines if line.split()
            and line.split()[0] in V.CYCLES}
    assert set(rows) == set(V.CYCLES)
    for name, cols in rows.items():
        assert cols[-1] == "PASS", res.stdout
        assert len(cols) == 11, cols
        demand_traction, demand_brake = float(cols[1]), float(cols[2])
        assert 0 < demand_traction <= V.LIMITS.traction and 0 < demand_brake <= V.LIMITS.brake
        assert int(cols[6]) == 0, "no EPA violations"
        png = out / f"{name}.png"
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert png.stat().st_size > 20_000, "a plot with content"


def test_run_cycles_exits_non_zero_when_a_verdict_fails(fmu_path, tmp_path, capsys):
    """With a traction limit below the UDDS/HWFET demand peaks (about 2.4-2.5 kN) the verdict
    fails, and says why."""
    import run_cycles

    status = run_cycles.main([fmu_path, "--out", str(tmp_path), "--step", "0.1",
                              "--traction-limit", "2000"])
    assert status == 1
    printed = capsys.readouterr().out
    assert "FAIL udds: demand traction 2494 N > 2000 N" in printed, printed
