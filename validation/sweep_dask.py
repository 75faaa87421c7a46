#!/usr/bin/env python3
"""The sweep of `vehicle-body sweep SPEC`, on Dask distributed through fmpy.

    python validation/sweep_dask.py SPEC [--fmu FMU] [--out CSV] [--scheduler ADDRESS]
                                         [--workers N]

The same JSON spec (parameter ranges: grid and Monte Carlo, x cycles x seeds; see
crates/vehicle-sweep/src/spec.rs) expanded the same way, the same closed loop (`vehicle.Driver`
and `vehicle.closed_loop`, a port of the Rust driver), the same CSV rows: same verdicts, figures
equal to round-off (tested to 1e-9 relative in test_sweep_dask.py).

It follows fmpy's parameter-variation pattern: each Dask worker loads the FMU once (the archive
is scattered to the workers, so they need no shared file system) and keeps one FMU2Slave; per run
it does terminate -> reset -> set parameters -> initialize -> steps. By default it starts a
LocalCluster with one single-threaded worker process per core (the driver is Python, so threads
would share one GIL); `--scheduler tcp://host:8786` joins an existing cluster instead, so the same
command scales to many machines (each worker needs fmpy and numpy; this script uploads the
validation modules it needs).
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import vehicle as V  # noqa: E402

DEFAULT_STEP_S = 0.1
FORMS = ('a number, a list of numbers, {"linspace": [from, to, n]}, {"uniform": [low, high]} '
         'or {"normal": [mean, sd]}')

COLUMNS = ["verdict", "findings", "demand_peak_traction_N", "demand_peak_brake_N",
           "demand_peak_power_W", "margin_traction_N", "margin_brake_N", "margin_power_W",
           "epa_violations", "epa_violation_time_s", "epa_min_margin_kmh", "rms_error_kmh",
           "max_error_kmh", "applied_peak_traction_N", "applied_peak_brake_N",
           "applied_peak_power_W", "binding_traction_s", "binding_power_s", "binding_brake_s",
           "distance_m", "traction_Wh_per_km", "brake_Wh_per_km"]


class SpecError(ValueError):
    """A spec that cannot be swept; the message says why."""


# --- the spec, expanded as crates/vehicle-sweep/src/spec.rs does ----------------------------------

class SplitMix64:
    """SplitMix64, as the Rust sweep draws its Monte Carlo parameters."""

    MASK = (1 << 64) - 1

    def __init__(self, seed: int):
        self.state = seed & self.MASK

    def next_u64(self) -> int:
        self.state = (self.state + 0x9E3779B97F4A7C15) & self.MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self.MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self.MASK
        return z ^ (z >> 31)

    def uniform(self) -> float:
        return (self.next_u64() >> 11) * (1.0 / 9007199254740992.0)


def _number(name, x, what):
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
        raise SpecError(f"parameter {name}: {what} must be a finite number, not {json.dumps(x)}")
    return float(x)


def _range(name, v):
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return ("values", [_number(name, v, "a value")])
    if isinstance(v, list):
        if not v:
            raise SpecError(f"parameter {name}: an empty list gives no runs")
        return ("values", [_number(name, x, "each listed value") for x in v])
    if isinstance(v, dict) and len(v) == 1:
        (form, args), = v.items()
        if form == "linspace":
            if not (isinstance(args, list) and len(args) == 3):
                raise SpecError(f"parameter {name}: linspace takes [from, to, n]")
            a, b = _number(name, args[0], "from"), _number(name, args[1], "to")
            n = args[2]
            if not (isinstance(n, int) and not isinstance(n, bool) and n >= 1):
                raise SpecError(f"parameter {name}: linspace: n = {n} must be a whole number >= 1")
            if n == 1:
                return ("values", [a])
            return ("values", [b if i == n - 1 else a + (b - a) * (i / (n - 1)) for i in range(n)])
        if form in ("uniform", "normal"):
            if not (isinstance(args, list) and len(args) == 2):
                raise SpecError(f'parameter {name}: {{"{form}": ...}} takes two numbers')
            x, y = _number(name, args[0], form), _number(name, args[1], form)
            if form == "uniform" and x >= y:
                raise SpecError(f"parameter {name}: uniform: low = {x} must be below high = {y}")
            if form == "normal" and y < 0.0:
                raise SpecError(f"parameter {name}: normal: sd = {y} must be >= 0")
            return (form, (x, y))
        raise SpecError(f'parameter {name}: unknown form "{form}"; use {FORMS}')
    raise SpecError(f"parameter {name}: {json.dumps(v)} is not a range; use {FORMS}")


def _seeds(v):
    def seed(x):
        if isinstance(x, bool) or not isinstance(x, int) or not 0 <= x < 1 << 64:
            raise SpecError(f"seeds: {json.dumps(x)} is not a whole number >= 0 (a 64-bit seed)")
        return x
    if isinstance(v, list) and v:
        return [seed(x) for x in v]
    if isinstance(v, dict) and set(v) == {"first", "count"}:
        first, count = seed(v["first"]), seed(v["count"])
        if count == 0:
            raise SpecError("seeds: count = 0 gives no runs")
        return list(range(first, first + count))
    raise SpecError('seeds: give a non-empty list of integers or {"first": s, "count": n}')


def read_spec(path) -> dict:
    """The spec as {step_s, cycles (V.Cycle), names, vehicles: [(seed, values)]}, in run order
    (grid points with the last parameter fastest, then seeds; cycles innermost)."""
    path = Path(path)
    raw = json.loads(path.read_text())
    unknown = set(raw) - {"step_s", "cycles", "parameters", "seeds"}
    if unknown:
        raise SpecError(f"{path}: unknown field(s) {sorted(unknown)}, expected step_s, cycles, "
                        "parameters, seeds")
    step = raw.get("step_s", DEFAULT_STEP_S)
    if not (isinstance(step, (int, float)) and math.isfinite(step) and step > 0):
        raise SpecError(f"step_s = {step}: the communication step must be a finite number > 0")
    if not raw.get("cycles"):
        raise SpecError("cycles: name at least one cycle (udds, hwfet, wltc_class2, all, or a "
                        "CSV file)")
    cycles = []
    for c in raw["cycles"]:
        names = list(V.CYCLES) if c.lower() == "all" else [c]
        for n in names:
            if n.lower() in V.CYCLES:
                cyc = V.read_cycle(n.lower())
            else:
                p = Path(n) if Path(n).is_absolute() else path.parent / n
                cyc = V.read_cycle(p)
            if all(x.name != cyc.name for x in cycles):
                cycles.append(cyc)
    params = sorted((raw.get("parameters") or {}).items())
    ranges = [(n, _range(n, v)) for n, v in params]
    random = any(kind != "values" for _, (kind, _) in ranges)
    if random and "seeds" not in raw:
        raise SpecError('seeds: a parameter is random (uniform/normal): give "seeds"')
    if not random and "seeds" in raw:
        raise SpecError('seeds: no parameter is random, so every seed would repeat the same '
                        'runs: drop "seeds"')
    seeds = _seeds(raw["seeds"]) if random else [None]
    grid = [(i, vals) for i, (_, (kind, vals)) in enumerate(ranges) if kind == "values"]
    points = math.prod(len(vals) for _, vals in grid)
    vehicles = []
    for p in range(points):
        values = [math.nan] * len(ranges)
        rest = p
        for i, vals in reversed(grid):
            values[i] = vals[rest % len(vals)]
            rest //= len(vals)
        for s in seeds:
            vv = list(values)
            if s is not None:
                rng = SplitMix64(s)
                for i, (_, (kind, args)) in enumerate(ranges):
                    if kind == "uniform":
                        lo, hi = args
                        vv[i] = lo + (hi - lo) * rng.uniform()
                    elif kind == "normal":
                        mean, sd = args
                        u1, u2 = rng.uniform(), rng.uniform()
                        z = math.sqrt(-2.0 * math.log(1.0 - u1)) * math.cos(2.0 * math.pi * u2)
                        vv[i] = mean + sd * z
            vehicles.append((s, vv))
    return {"step_s": float(step), "cycles": cycles, "names": [n for n, _ in ranges],
            "vehicles": vehicles}


def check_names(names, fmu_path) -> None:
    """Every spec parameter must be a parameter of the FMU or its `theta` input (did-you-mean
    for a near miss), checked before any worker starts."""
    import difflib

    from fmpy import read_model_description

    md = read_model_description(str(fmu_path))
    settable = [v.name for v in md.modelVariables
                if v.causality == "parameter" or v.name == "theta"]
    for n in names:
        if n not in settable:
            norm = {s.lower().replace("_", ""): s for s in settable}
            close = difflib.get_close_matches(n.lower().replace("_", ""), list(norm), n=1)
            hint = f" (did you mean {norm[close[0]]}?)" if close else ""
            raise SpecError(f"parameter {n}: the FMU has no such parameter{hint}; it has: "
                            + ", ".join(settable))


# --- one run on a worker ------------------------------------------------------------------------

_WORKER_STATE: dict = {}


def _slave(fmu_bytes: bytes):
    """This worker's one FMU2Slave, loaded on first use (fmpy's parameter-variation pattern)."""
    key = hashlib.sha256(fmu_bytes).hexdigest()
    state = _WORKER_STATE.get(key)
    if state is None:
        from fmpy import extract, read_model_description

        tmp = Path(tempfile.mkdtemp(prefix="sweep-dask-"))
        fmu = tmp / "VehicleBody.fmu"
        fmu.write_bytes(fmu_bytes)
        md = read_model_description(str(fmu))
        unzipdir = extract(str(fmu), str(tmp / "unzipped"))
        slave = V.Slave(unzipdir, md, instance_name=f"sweep-{os.getpid()}")
        outputs = {v.name for v in md.modelVariables if v.causality == "output"}
        energy = {"E_traction", "E_brake"} <= outputs
        state = _WORKER_STATE[key] = (slave, energy)
    return state


def run_one(fmu_bytes: bytes, run: int, cycle_data, step: float, names, seed, values) -> dict:
    """One run: reset, parameters, initialization, the closed loop, the row. The cycle comes as
    plain data, (name, times, speeds), so that it pickles whatever version of `vehicle` the
    worker imported."""
    import numpy as np

    name, t, v = cycle_data
    cycle = V.Cycle(name, np.array(t, dtype=float), np.array(v, dtype=float))
    slave, energy = _slave(fmu_bytes)
    slave.restart(dict(zip(names, values)), cycle.start, cycle.end)
    # The values the FMU holds, read back, as the Rust sweep's driver and demand model use them.
    g = dict(zip(("m", "g", "Cr", "rho_a", "A_f", "C_d", "F_traction_max", "F_brake_max",
                  "P_traction_max", "theta"),
                 slave.get("m", "g", "Cr", "rho_a", "A_f", "C_d", "F_traction_max",
                           "F_brake_max", "P_traction_max", "theta")))
    body = V.Body(g["m"], g["g"], g["Cr"], g["rho_a"], g["A_f"], g["C_d"])
    limits = V.Limits(g["F_traction_max"], g["F_brake_max"], g["P_traction_max"])
    tr = V.closed_loop(slave, cycle, step, body, g["theta"], limits)
    e = slave.get("E_traction", "E_brake") if energy else None
    cl = V.ClosedLoop.of(cycle, step, tr)
    r = cl.figures
    peaks = V.demand_peaks(cycle, body, g["theta"])
    # verify's verdict (`vehicle.judge`, its Python port), as the Rust sweep calls verify's.
    j = V.judge(peaks, cl, limits)
    d = {k: getattr(peaks, k).value for k in ("traction", "brake", "power")}
    lim = {"traction": limits.traction, "brake": limits.brake, "power": limits.power}
    km = cycle.distance / 1000.0
    row = {"run": run, "cycle": cycle.name, "seed": seed, **dict(zip(names, values)),
           "verdict": j.verdict, "findings": ";".join(f["limit"] for f in j.findings),
           "demand_peak_traction_N": d["traction"], "demand_peak_brake_N": d["brake"],
           "demand_peak_power_W": d["power"],
           "margin_traction_N": lim["traction"] - d["traction"],
           "margin_brake_N": lim["brake"] - d["brake"],
           "margin_power_W": lim["power"] - d["power"], **r,
           "traction_Wh_per_km": e[0] / 3600.0 / km if e else None,
           "brake_Wh_per_km": e[1] / 3600.0 / km if e else None}
    return row


def _field(x) -> str:
    if x is None:
        return ""
    if isinstance(x, float):
        return repr(float(x))
    return str(x)


def write_rows(path, names, rows) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = ["run", "cycle", "seed", *names, *COLUMNS]
    with open(path, "w") as f:
        f.write(",".join(header) + "\n")
        for r in rows:
            f.write(",".join(_field(r[c]) for c in header) + "\n")


def sweep(spec_path, fmu_path, out, scheduler=None, workers=None, log=sys.stderr) -> dict:
    """Runs the spec on a Dask cluster; returns a summary and writes the CSV in spec order."""
    from distributed import Client, LocalCluster, as_completed

    # Submit this module's `run_one` by reference (not a pickled copy of `__main__`'s), so that
    # each worker imports the module once and keeps its one FMU instance between runs.
    import sweep_dask

    started = time.monotonic()
    spec = read_spec(spec_path)
    check_names(spec["names"], fmu_path)
    fmu_bytes = Path(fmu_path).read_bytes()
    jobs = [(vi * len(spec["cycles"]) + ci, (cycle.name, cycle.t.tolist(), cycle.v.tolist()),
             seed, values)
            for vi, (seed, values) in enumerate(spec["vehicles"])
            for ci, cycle in enumerate(spec["cycles"])]
    cluster = None
    if scheduler:
        client = Client(scheduler)
    else:
        n = workers or os.cpu_count() or 1
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                               dashboard_address=None)
        client = Client(cluster)
    try:
        # load=False: the workers import them when a task needs them; loading them now would
        # also reload them in a LocalCluster's in-process scheduler, i.e. in this process.
        for module in ("closed_form.py", "vehicle.py", "sweep_dask.py"):
            client.upload_file(str(HERE / module), load=False)
        fmu_future = client.scatter(fmu_bytes, broadcast=True)
        runs_started = time.monotonic()
        futures = [client.submit(sweep_dask.run_one, fmu_future, run, cycle, spec["step_s"], spec["names"],
                                 seed, values, key=f"sweep-run-{run}-{time.time_ns()}", pure=False)
                   for run, cycle, seed, values in jobs]
        rows = {}
        for fut in as_completed(futures):
            r = fut.result()
            rows[r["run"]] = r
        runs_s = time.monotonic() - runs_started
        n_workers = len(client.scheduler_info()["workers"])
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    ordered = [rows[i] for i in range(len(jobs))]
    write_rows(out, spec["names"], ordered)
    passed = sum(r["verdict"] == "pass" for r in ordered)
    findings = sum(bool(r["findings"]) for r in ordered)
    summary = {"runs": len(jobs), "passed": passed, "with_findings": findings,
               "workers": n_workers, "runs_s": runs_s, "total_s": time.monotonic() - started}
    print(f"sweep_dask: {len(jobs)} runs ({passed} pass, {len(jobs) - passed} fail, {findings} "
          f"with findings) in {runs_s:.2f} s on {n_workers} worker(s), "
          f"{len(jobs) / runs_s:.2f} runs/s ({summary['total_s']:.2f} s in all); rows in {out}",
          file=log)
    return summary


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("spec", type=Path, help="the sweep spec (JSON), as for vehicle-body sweep")
    parser.add_argument("--fmu", type=Path, default=V.ROOT / "fmus" / "VehicleBody.fmu",
                        help="the FMU (default: fmus/VehicleBody.fmu)")
    parser.add_argument("--out", type=Path, default=Path("out/sweep-dask.csv"),
                        help="the CSV to write (default: out/sweep-dask.csv)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="join this Dask scheduler (e.g. tcp://10.0.0.5:8786) instead of "
                             "starting a LocalCluster")
    parser.add_argument("--workers", type=int,
                        help="LocalCluster worker processes (default: one per core)")
    args = parser.parse_args(argv)
    if not args.fmu.is_file():
        parser.error(f"{args.fmu} is not a file (run `cargo run --release -- package` first)")
    try:
        sweep(args.spec, args.fmu, args.out, args.scheduler, args.workers)
    except (SpecError, OSError, json.JSONDecodeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
