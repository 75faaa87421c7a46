"""Run the test bench `fmus/VehicleTestBench.ssp` (DriveCycle -> Driver -> VehicleBody, the body's
speed fed back) in two co-simulation engines: fmpy's `fmpy.ssp.simulate_ssp` and the Open
Simulation Platform's libcosim (`libcosimpy`).

    python validation/bench.py fmpy     --cycle 2            # HWFET in fmpy, prints v(end)
    python validation/bench.py libcosim --cycle 3 --out w.npz
    python validation/bench.py fmpy --ssp other.ssp --set body.m=2000

Both engines step every FMU in parallel from the outputs of the last communication point (Jacobi)
with a fixed step. Each run returns the communication points t_1 .. t_N (t_k = k h, t_N = the
cycle's end) and the connectors' values there, so runs of the two engines line up sample by sample.

What each engine needs, as found on fmpy 0.3.32 and libcosimpy 0.0.6:
- fmpy's `simulate_ssp` ignores the SSD's ParameterBindings, DefaultExperiment and step size:
  `fmpy_parameters` reads the bindings (`read_ssd` parses the .ssv files) and passes them as its
  `parameter_set` (names `<component>.<variable>`), and the stop time is `T - h/2` (fmpy adds the
  step up in floating point and would take one step too many). Its rows are labelled with the
  start of their step, so row k holds the values at t_{k+1}.
- libcosim applies the bindings itself; its times are integer nanoseconds. It aborts the process
  on some inputs (Enumerations), so the tests run it in a subprocess (`run_in_subprocess`).
"""
import argparse
import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
SSP = ROOT / "fmus" / "VehicleTestBench.ssp"
STEP = 0.01

#: The DriveCycle FMU's `cycle` codes (its modelDescription.xml names them).
CYCLE_CODES = {1: "udds", 2: "hwfet", 3: "wltc_class2"}

#: What a run records: (component, connector).
OBSERVED = [("body", "v"), ("body", "x"), ("driver", "F_traction"), ("driver", "F_brake"),
            ("cycle", "v_ref")]


def cycle_end(code: int) -> float:
    """The cycle's last sample time, s (the files the DriveCycle FMU ships)."""
    import vehicle as V
    return float(V.read_cycle(CYCLE_CODES[code]).t[-1])


def fmpy_parameters(ssp, overrides=None):
    """The SSD's parameter bindings (and `overrides`, {"comp.var": value}) as fmpy's ParameterSet."""
    from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd

    ssd = read_ssd(str(ssp), validate=True)
    values = {}
    for comp in find_components(ssd.system):
        for binding in comp.parameterBindings:
            for pset in binding.parameterValues:
                for p in pset.parameters:
                    values[f"{comp.name}.{p.name}"] = (p.type, p.value)
    for name, value in (overrides or {}).items():
        kind = values.get(name, ("Real", None))[0]
        values[name] = (kind, value)
    ps = ParameterSet(name="bindings")
    for name, (kind, value) in values.items():
        if kind == "Boolean":  # fmpy sets Booleans as `value != 0.0`: the string "false" is True
            value = 1.0 if str(value).strip().lower() in ("true", "1") else 0.0
        ps.parameters.append(Parameter(name=name, type=kind, value=value))
    return ps


def run_fmpy(ssp=SSP, cycle=1, step=STEP, stop=None, overrides=None):
    """The bench in fmpy: {"t": t_1..t_N, "body.v": ..., ...}."""
    from fmpy.ssp.simulation import simulate_ssp

    stop = cycle_end(cycle) if stop is None else stop
    overrides = {"cycle.cycle": cycle, **(overrides or {})}
    res = simulate_ssp(str(ssp), stop_time=stop - step / 2, step_size=step,
                       parameter_set=fmpy_parameters(ssp, overrides))
    n = len(res)
    # The communication points, and the times fmpy passed (summed in floating point).
    out = {"t": np.arange(1, n + 1) * step, "t_engine": np.asarray(res["time"]) + step}
    for comp, name in OBSERVED:
        out[f"{comp}.{name}"] = np.asarray(res[f"{comp}.{name}"], dtype=float)
    out["cycle.done"] = np.asarray(res["cycle.done"], dtype=bool)
    return out


def run_libcosim(ssp=SSP, cycle=1, step=STEP, stop=None, overrides=None):
    """The bench in libcosim: {"t": t_1..t_N, "body.v": ..., ...}."""
    from libcosimpy.CosimEnums import CosimVariableType
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)  # the default prints the FMI Library's debug lines
    stop = cycle_end(cycle) if stop is None else stop
    h_ns = round(step * 1e9)
    n = round(stop / step)
    ex = CosimExecution.from_ssp_file(str(ssp), step_size=h_ns)
    series = CosimObserver.create_time_series(buffer_size=n + 2)
    ex.add_observer(series)
    last = CosimObserver.create_last_value()
    ex.add_observer(last)
    index, refs = {}, {}
    for comp in ("cycle", "driver", "body"):
        index[comp] = ex.slave_index_from_instance_name(comp)
        refs[comp] = {v.name.decode(): (v.reference, CosimVariableType(v.type))
                      for v in ex.slave_variables(index[comp])}
    setters = {CosimVariableType.REAL: (ex.real_initial_value, float),
               CosimVariableType.INTEGER: (ex.integer_initial_value, int),
               CosimVariableType.BOOLEAN: (ex.boolean_initial_value, bool)}
    for name, value in {"cycle.cycle": cycle, **(overrides or {})}.items():
        comp, var = name.split(".", 1)
        ref, kind = refs[comp][var]
        set_initial, cast = setters[kind]
        assert set_initial(index[comp], ref, cast(float(value))), f"cannot set {name}"
    for comp, name in OBSERVED:
        series.start_time_series(index[comp], ref_of(refs, comp, name), CosimVariableType.REAL)
    assert ex.simulate_until(n * h_ns), "libcosim stopped early"
    out = {}
    for comp, name in OBSERVED:
        t_ns, _, values = series.time_series_real_samples(
            index[comp], ref_of(refs, comp, name), from_step=1, sample_count=n)
        out["t"] = np.asarray(t_ns, dtype=float) * 1e-9
        out[f"{comp}.{name}"] = np.asarray(values, dtype=float)
    # libcosimpy 0.0.6 has no Boolean time series: `done` at the end only.
    out["cycle.done"] = np.asarray(
        last.last_boolean_values(index["cycle"], [ref_of(refs, "cycle", "done")]), dtype=bool)
    return out


def ref_of(refs, comp, name):
    return refs[comp][name][0]


ENGINES = {"fmpy": run_fmpy, "libcosim": run_libcosim}


def run_in_subprocess(engine, ssp=SSP, cycle=1, step=STEP, overrides=None, out=None):
    """`python bench.py <engine> ...` as a child process (libcosim can abort its process), with
    the result in the .npz file `out`. Returns the Popen; `load(out)` reads the result."""
    cmd = [sys.executable, str(Path(__file__).resolve()), engine, "--ssp", str(ssp),
           "--cycle", str(cycle), "--step", repr(step), "--out", str(out)]
    for name, value in (overrides or {}).items():
        cmd += ["--set", f"{name}={value}"]
    return subprocess.Popen(cmd, cwd=Path(__file__).resolve().parent,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def load(path):
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("engine", choices=sorted(ENGINES))
    ap.add_argument("--ssp", default=str(SSP))
    ap.add_argument("--cycle", type=int, default=1, choices=sorted(CYCLE_CODES))
    ap.add_argument("--step", type=float, default=STEP)
    ap.add_argument("--set", action="append", default=[], metavar="COMPONENT.VAR=VALUE")
    ap.add_argument("--out", help="write the series to this .npz file")
    a = ap.parse_args(argv)
    overrides = dict(s.split("=", 1) for s in a.set)
    res = ENGINES[a.engine](a.ssp, a.cycle, a.step, overrides=overrides)
    if a.out:
        np.savez(a.out, **res)
    print(json.dumps({"engine": a.engine, "cycle": CYCLE_CODES[a.cycle], "steps": len(res["t"]),
                      "t_end": float(res["t"][-1]), "v_end": float(res["body.v"][-1]),
                      "x_end": float(res["body.x"][-1]), "done_end": bool(res["cycle.done"][-1])}))


if __name__ == "__main__":
    main()
