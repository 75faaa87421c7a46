"""Runs each third-party importer that is installed on the FMI 2 and FMI 3 archives and prints
the table of issue #23: importer and version x FMI 2 CS / FMI 2 ME / FMI 3 CS / FMI 3 ME, with
the worst relative error of v and x against the closed form (validation/closed_form.py, which
shares no code with the FMU) and whether the stop was found within 1e-6 s.

Usage (validation/importers/run.sh sets this up):

    python compare.py FMI2_FMU FMI3_FMU

Each importer runs with its default options (solver, tolerances, output interval); only the
scenario is given: the start value v0 and the inputs as the importer takes them (an input table
or file). The scenarios, each ending in a stop under the brake:

- stop: v0 = 20 m/s, F_brake = 6000 N from the start (only where start values can be set);
- breakaway: from rest, F_traction = 2000 N, at t = 3 s the brake instead;
- roll-back: from rest on a grade of 0.1 rad, no brake, at t = 3 s the brake.

A cell is `v E x E stop S`: E the worst of |y - y_exact| / max(1, |y_exact|) over every sample
of every scenario, S `yes` when every stop was found within 1e-6 s (a sample with v = 0 within
1e-6 s of the exact stop time, and none before), else the worst stop-time error. An importer
that reports only its output grid (Co-Simulation) finds a stop only to that grid, though it is
exact on it, and a fixed-step integrator without event location (explicit Euler: fmusim's
default, the Compliance Checker) finds it at the end of the step that crosses it: such a cell
says `within its step` with the error and the step (the median spacing of its output times).
`**reverses**` marks a car that moved again (|v| > 1e-9) after its stop under the brake, with
the largest |v|. A failure shows the importer's message; an importer that fails on some
scenarios gets the numbers of the others (`on stop`) and each failure with its message.
"""
from __future__ import annotations

import csv
import math
import os
import shutil
import multiprocessing
import subprocess
import sys
import tempfile
import traceback
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import closed_form as C  # noqa: E402

BODY = C.Body()
STOP_WITHIN = 1e-6
T_BRAKE = 3.0


@dataclass(frozen=True)
class Scenario:
    name: str
    v0: float
    #: (start time, F_traction, F_brake, theta), the inputs held from each start time on.
    phases: tuple
    stop_time: float

    def exact(self, t: float) -> tuple[float, float]:
        x, v = 0.0, self.v0
        for k, (start, ft, fb, th) in enumerate(self.phases):
            end = self.phases[k + 1][0] if k + 1 < len(self.phases) else math.inf
            if t <= start:
                break
            x, v = C.advance(BODY, ft, fb, th, x, v, min(t, end) - start)
        return x, v

    def exact_stop(self) -> float:
        lo, hi = self.phases[-1][0], self.stop_time
        assert self.exact(lo)[1] != 0.0 and self.exact(hi)[1] == 0.0, self.name
        while hi - lo > 1e-12:
            mid = 0.5 * (lo + hi)
            if self.exact(mid)[1] == 0.0:
                hi = mid
            else:
                lo = mid
        return hi


SCENARIOS = [
    Scenario("stop", 20.0, ((0.0, 0.0, 6000.0, 0.0),), 8.0),
    Scenario("breakaway", 0.0, ((0.0, 2000.0, 0.0, 0.0), (T_BRAKE, 0.0, 6000.0, 0.0)), 6.0),
    Scenario("roll-back", 0.0, ((0.0, 0.0, 0.0, 0.1), (T_BRAKE, 0.0, 6000.0, 0.1)), 6.0),
]
INPUTS = ("F_traction", "F_brake", "theta", "v_wind")
COLUMNS = [("2", "CS"), ("2", "ME"), ("3", "CS"), ("3", "ME")]


class Skip(Exception):
    """The importer cannot run this interface (it says why)."""


def input_rows(sc: Scenario):
    """The inputs as a table with a repeated time point at each jump (value after it last)."""
    rows = []
    for k, (start, *u) in enumerate(sc.phases):
        end = sc.phases[k + 1][0] if k + 1 < len(sc.phases) else sc.stop_time
        rows.append((start, *u, 0.0))
        rows.append((end, *u, 0.0))
    return rows


def write_input_csv(sc: Scenario, path: Path, quote: bool = False) -> Path:
    q = (lambda s: f'"{s}"') if quote else (lambda s: s)
    with open(path, "w") as f:
        f.write(",".join(q(c) for c in ("time",) + INPUTS) + "\n")
        for r in input_rows(sc):
            f.write(",".join(repr(float(x)) for x in r) + "\n")
    return path


def read_csv(path: Path):
    """(time, x, v) from a result CSV with a header naming time, x and v (quotes allowed)."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    head = [h.strip().strip('"') for h in rows[0]]
    it, ix, iv = head.index("time"), head.index("x"), head.index("v")
    return [(float(r[it]), float(r[ix]), float(r[iv])) for r in rows[1:] if r]


@dataclass
class Score:
    ev: float = 0.0
    ex: float = 0.0
    stop_err: float = 0.0
    stop_ok: bool = True
    #: Every stop found within one output step after the exact one.
    within_step: bool = True
    #: The largest of the scenarios' typical (median) spacings of output times.
    step: float = 0.0
    #: The largest |v| after a stop under the brake.
    reversed_v: float = 0.0
    grid_only: bool = False
    scenarios: int = 0

    def add(self, sc: Scenario, samples, grid_only: bool):
        t_stop = sc.exact_stop()
        found = None
        times = sorted({t for t, _, _ in samples})
        gaps = sorted(b - a for a, b in zip(times, times[1:]))
        step = gaps[len(gaps) // 2] if gaps else 0.0  # the typical (median) output step
        for t, x, v in samples:
            xe, ve = sc.exact(t)
            self.ev = max(self.ev, abs(v - ve) / max(1.0, abs(ve)))
            self.ex = max(self.ex, abs(x - xe) / max(1.0, abs(xe)))
            if found is None and t >= sc.phases[-1][0] and t > 0 and abs(v) <= 1e-9:
                found = t
            elif found is not None and t > found + 1e-12 and abs(v) > 1e-9:
                self.reversed_v = max(self.reversed_v, abs(v))
        err = math.inf if found is None else found - t_stop
        if abs(err) > abs(self.stop_err):
            self.stop_err = err
        self.stop_ok &= abs(err) <= STOP_WITHIN
        self.within_step &= -STOP_WITHIN <= err <= step * (1 + 1e-9) + STOP_WITHIN
        self.step = max(self.step, step)
        self.grid_only |= grid_only
        self.scenarios += 1

    def cell(self) -> str:
        if self.stop_ok:
            stop = "yes"
        elif self.grid_only and math.isfinite(self.stop_err):
            stop = f"to its output grid ({self.stop_err:+.1e} s)"
        elif self.within_step:
            stop = f"within its step ({self.stop_err:+.1e} s, step {self.step:.1e} s)"
        else:
            stop = f"NO ({self.stop_err:+.1e} s)"
        cell = f"v {self.ev:.1e} x {self.ex:.1e} stop {stop}"
        if self.reversed_v > 0:
            cell += f", **reverses** (|v| up to {self.reversed_v:.2g} m/s)"
        return cell


# --- the importers ------------------------------------------------------------------------------


def fmpy_importer():
    import fmpy
    import numpy as np

    def run(fmu: str, fmi: str, kind: str, sc: Scenario):
        rows = input_rows(sc)
        signal = np.array(rows, dtype=[("time", np.float64)] + [(n, np.float64) for n in INPUTS])
        res = fmpy.simulate_fmu(
            fmu,
            fmi_type="CoSimulation" if kind == "CS" else "ModelExchange",
            stop_time=sc.stop_time,
            start_values={"v0": sc.v0},
            input=signal,
            output=["x", "v"],
        )
        return [(float(t), float(x), float(v)) for t, x, v in zip(res["time"], res["x"], res["v"])]

    return f"fmpy {fmpy.__version__}", run


def fmucheck_importer(exe: str):
    # It prints "FMI compliance checker <version> [FMILibrary: <version>] ..." first; a build
    # outside its Subversion tree says "Test" for both, so $FMUCHECK_VERSION can name them.
    out = subprocess.run([exe], capture_output=True, text=True)
    first = (out.stdout + out.stderr).strip().splitlines()[:1] or [""]
    version = os.environ.get("FMUCHECK_VERSION") or first[0].replace(
        "FMI compliance checker", "").split(" build date")[0].strip() or "?"

    def run(fmu: str, fmi: str, kind: str, sc: Scenario):
        if fmi == "3":
            raise Skip("FMI 3 not supported by the FMU Compliance Checker")
        if sc.v0 != 0.0:
            raise Skip("no way to set a start value (v0)")
        with tempfile.TemporaryDirectory() as d:
            inp = write_input_csv(sc, Path(d) / "in.csv", quote=True)
            res = Path(d) / "out.csv"
            p = subprocess.run([exe, "-k", kind.lower(), "-s", str(sc.stop_time), "-i", str(inp),
                                "-o", str(res), "-l", "3", fmu], capture_output=True, text=True)
            if p.returncode != 0 or not res.exists():
                raise RuntimeError(" ".join((p.stdout + p.stderr).strip().splitlines()[-1:]))
            return read_csv(res)

    return f"FMU Compliance Checker {version}", run


def fmusim_importer(exe: str, solver: str | None = None):
    """fmusim with its defaults, or with `--solver` (its ME integrator: euler, the default, or
    cvode)."""
    out = subprocess.run([exe, "--version"], capture_output=True, text=True)
    # "fmusim 0.0.39 (x86_64-linux)"
    words = (out.stdout + out.stderr).split()
    version = words[1] if len(words) > 1 else "?"

    def run(fmu: str, fmi: str, kind: str, sc: Scenario):
        if solver and kind == "CS":
            raise Skip("--solver is for Model Exchange")
        with tempfile.TemporaryDirectory() as d:
            inp = write_input_csv(sc, Path(d) / "in.csv")
            res = Path(d) / "out.csv"
            p = subprocess.run([exe, "--interface-type", kind.lower(), "--stop-time",
                                str(sc.stop_time), "--start-value", "v0", str(sc.v0),
                                "--input-file", str(inp), "--output-file", str(res)]
                               + (["--solver", solver] if solver else []) + [fmu],
                               capture_output=True, text=True)
            if p.returncode != 0 or not res.exists():
                raise RuntimeError(" ".join((p.stdout + p.stderr).strip().splitlines()[-1:]))
            return read_csv(res)

    return f"fmusim {version}" + (f" --solver {solver}" if solver else ""), run


def pyfmi_importer():
    import assimulo
    import numpy as np
    import pyfmi

    def run(fmu: str, fmi: str, kind: str, sc: Scenario):
        # PyFMI writes its log and result files into the working directory.
        here = os.getcwd()
        with tempfile.TemporaryDirectory() as d:
            os.chdir(d)
            try:
                model = pyfmi.load_fmu(os.path.join(here, fmu), kind=kind)
                model.set("v0", sc.v0)
                rows = np.array(input_rows(sc))
                res = model.simulate(final_time=sc.stop_time, input=(list(INPUTS), rows))
                return [(float(t), float(x), float(v))
                        for t, x, v in zip(res["time"], res["x"], res["v"])]
            finally:
                os.chdir(here)

    assimulo_version = getattr(assimulo, "__version__", "?")
    return f"PyFMI {pyfmi.__version__} (Assimulo {assimulo_version})", run


def libcosim_importer():
    from importlib.metadata import version

    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver

    from libcosimpy.CosimSlave import CosimLocalSlave

    def simulate(fmu: str, sc: Scenario, out):
        h = 10_000_000  # 0.01 s in ns
        ex = CosimExecution.from_step_size(step_size=h)
        slave = ex.add_local_slave(local_slave=CosimLocalSlave(fmu_path=fmu, instance_name="body"))
        refs = {v.name.decode(): v.reference for v in ex.slave_variables(slave)}
        series = CosimObserver.create_time_series(buffer_size=int(sc.stop_time / 0.01) + 2)
        ex.add_observer(series)
        manipulator = CosimManipulator.create_override()
        ex.add_manipulator(manipulator)
        ex.real_initial_value(slave, refs["v0"], sc.v0)
        for name in ("x", "v"):
            series.start_time_series(slave, refs[name], CosimVariableType.REAL)
        for k, (start, *u) in enumerate(sc.phases):
            end = sc.phases[k + 1][0] if k + 1 < len(sc.phases) else sc.stop_time
            if k == 0:
                for name, value in zip(INPUTS, [*u, 0.0]):
                    ex.real_initial_value(slave, refs[name], value)
            else:
                manipulator.slave_real_values(slave, [refs[n] for n in INPUTS], [*u, 0.0])
            assert ex.simulate_until(round(end * 1e9)), "libcosim stopped early"
        n = int(sc.stop_time / 0.01) + 1
        _, steps, xs = series.time_series_real_samples(slave, refs["x"], 0, n)
        _, _, vs = series.time_series_real_samples(slave, refs["v"], 0, n)
        times = [s * 0.01 for s in steps]
        out.send(list(zip(times, xs, vs)))

    def run(fmu: str, fmi: str, kind: str, sc: Scenario):
        if kind == "ME":
            raise Skip("Co-Simulation only")
        # In a child process: libcosim 0.0.6 crashes the process on some archives (every FMI 3
        # one tried, the Reference FMUs' BouncingBall among them), and the crash is the result.
        ctx = multiprocessing.get_context("fork")
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=simulate, args=(fmu, sc, send))
        child.start()
        send.close()
        try:
            samples = receive.recv()
        except EOFError:  # the child ended without sending: it died
            samples = None
        child.join()
        if samples is None or child.exitcode != 0:
            how = f"signal {-child.exitcode}" if child.exitcode < 0 else f"exit {child.exitcode}"
            raise RuntimeError(f"libcosim's process died ({how}) loading or running the FMU")
        return samples

    return f"libcosim (libcosimpy {version('libcosimpy')})", run


def importers():
    """(label, run) of every importer found, and (name, reason) of those skipped."""
    found, skipped = [], []
    for name, make in [("fmpy", fmpy_importer), ("PyFMI", pyfmi_importer),
                       ("libcosimpy", libcosim_importer)]:
        try:
            found.append(make())
        except ImportError as e:
            skipped.append((name, f"not installed ({e})"))
    for name, exe, makes in [
        ("FMU Compliance Checker", "fmuCheck.linux64", [fmucheck_importer]),
        ("fmusim", "fmusim", [fmusim_importer, lambda p: fmusim_importer(p, "cvode")]),
    ]:
        path = os.environ.get(exe.upper().replace(".", "_")) or shutil.which(exe)
        if path:
            found.extend(make(path) for make in makes)
        else:
            skipped.append((name, f"`{exe}` not on PATH"))
    return found, skipped


def main(argv):
    fmu2, fmu3 = argv[1], argv[2]
    found, skipped = importers()
    print("| importer | FMI 2 CS | FMI 2 ME | FMI 3 CS | FMI 3 ME |")
    print("|---|---|---|---|---|")
    for label, run in found:
        cells = []
        for fmi, kind in COLUMNS:
            fmu = fmu2 if fmi == "2" else fmu3
            score, skips, fails = Score(), [], []
            for sc in SCENARIOS:
                try:
                    score.add(sc, run(fmu, fmi, kind, sc), grid_only=kind == "CS")
                except Skip as s:
                    skips.append(f"{sc.name}: {s}")
                except Exception as e:  # the importer's own failure is the result
                    msg = " ".join(str(e).split())[:160] or type(e).__name__
                    fails.append((sc.name, msg))
                    if os.environ.get("IMPORTERS_TRACEBACK"):
                        traceback.print_exc()
            if fails and score.scenarios == 0:
                # Failed on every scenario it ran: one message (the first) says it.
                cell = f"**fails**: {fails[0][1]}"
                if len({m for _, m in fails}) > 1:
                    cell += " (" + "; ".join(f"{n}: {m}" for n, m in fails[1:]) + ")"
            elif score.scenarios == 0:
                cell = "— (" + "; ".join(sorted(set(str(s).split(": ", 1)[1]
                                                     for s in skips))) + ")"
            else:
                cell = score.cell()
                if fails:  # the numbers are those of the scenarios that ran
                    failed = {n for n, _ in fails}
                    skipped_names = {k.split(":", 1)[0] for k in skips}
                    ran = [sc.name for sc in SCENARIOS
                           if sc.name not in failed and sc.name not in skipped_names]
                    cell += f" on {', '.join(ran)}"
                    cell += "".join(f"; **fails** on {n}: {m}" for n, m in fails)
                cell += f" ({'; '.join(skips)})" if skips else ""
            cells.append(cell.replace("|", "\\|"))  # a message's "|h|" is no column
        print(f"| {label} | " + " | ".join(cells) + " |")
    for name, reason in skipped:
        print(f"skipped {name}: {reason}")


if __name__ == "__main__":
    main(sys.argv)
