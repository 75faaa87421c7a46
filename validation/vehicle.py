"""The shared pieces of the fmpy validation, used by the tests and by `run_cycles.py`.

One piece of code per idea:

* `read_cycle`: the three drive cycles of `cycles/` (1 Hz speed schedules);
* `demand`: the paper's force demand, computed here in Python, independently of the Rust code;
* `hold`: a zero-order-hold input signal in the form `fmpy.simulate_fmu` expects;
* `Slave`: one `fmpy.fmi2.FMU2Slave` instance, driven by name (set, doStep, get);
* `Driver`, `closed_loop` and `drive`: the closed loop exactly as `vehicle-body verify` and
  `sweep` run it (a port of crates/vehicle-driver and verify's `driver::run`, operation for
  operation, so that Python and Rust give the same numbers to round-off);
* `rate`: the closed loop's figures as the sweep's rows give them (tracking, EPA, peaks, binding);
* `demand_peaks`: the exact demand peaks over the cycle's interpolant (verify's `demand::summarize`);
* `epa_band`, `epa_check` and `epa_violations`: the EPA speed tolerance, +-2 mph within +-1 s.

Only fmpy, numpy and (in `plot_cycle`) matplotlib are used.
"""
from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from closed_form import Body

ROOT = Path(__file__).resolve().parent.parent
CYCLES_DIR = ROOT / "cycles"

#: The cycle names, in the paper's order, and their files in `cycles/`.
CYCLES = {"udds": "udds.csv", "hwfet": "hwfet.csv", "wltc_class2": "wltc_class2.csv"}

MPH = 0.44704  # m/s, exact (1 mile = 1609.344 m)
KMH = 1.0 / 3.6  # m/s

#: EPA driver's trace tolerance (40 CFR 86.115-78): +-2 mph within +-1 s of the schedule.
EPA_SPEED_TOL = 2.0 * MPH
EPA_TIME_TOL = 1.0

#: Table 1 of the paper with Cr = 0.013 (the printed 0.31 cannot move the car; see README).
TABLE1 = Body()


@dataclass(frozen=True)
class Limits:
    """The measured limits of the paper: dynamometer traction, brake tester, peak wheel power."""

    traction: float = 2500.0  # N
    brake: float = 7460.0  # N (5850 N front + 1610 N rear)
    power: float = 92500.0  # W (124 hp)


LIMITS = Limits()


# --- drive cycles -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Cycle:
    """A speed schedule: sample times (s) and speeds (m/s), linear in between."""

    name: str
    t: np.ndarray
    v: np.ndarray

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0])

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])

    def speed(self, t) -> np.ndarray:
        """The schedule's speed at t (linear interpolation, held outside the cycle), vectorized;
        equal to `speed_at` up to round-off."""
        return np.interp(t, self.t, self.v)

    @cached_property
    def _lists(self):
        return self.t.tolist(), self.v.tolist()

    def speed_at(self, t: float) -> float:
        """The schedule's speed at one time, with exactly the Rust reader's arithmetic
        (`Cycle::speed_at`): the closed loop and the EPA check use this one."""
        ts, vs = self._lists
        if t <= ts[0]:
            return vs[0]
        if t >= ts[-1]:
            return vs[-1]
        j = bisect.bisect_right(ts, t)
        t0, t1, v0, v1 = ts[j - 1], ts[j], vs[j - 1], vs[j]
        return v0 + (v1 - v0) * ((t - t0) / (t1 - t0))

    @cached_property
    def distance(self) -> float:
        """The schedule's distance, m (trapezoids, as `CycleStats::distance_m`)."""
        ts, vs = self._lists
        d = 0.0
        for i in range(1, len(ts)):
            d += 0.5 * (vs[i - 1] + vs[i]) * (ts[i] - ts[i - 1])
        return d


def read_cycle(name_or_path) -> Cycle:
    """Read a cycle CSV of `cycles/` (columns `time_s`, `speed_kmh`, ...) by name or path."""
    path = Path(name_or_path)
    if not path.exists():
        path = CYCLES_DIR / CYCLES[str(name_or_path)]
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time_s"]) for r in rows])
    # Divide, as the Rust reader does, so that both read the same m/s to the last bit.
    v = np.array([float(r["speed_kmh"]) / 3.6 for r in rows]) + 0.0
    if not (np.all(np.diff(t) > 0) and np.all(v >= 0)):
        raise ValueError(f"{path}: times must increase and speeds be >= 0")
    return Cycle(path.stem, t, v)


# --- the force demand (the paper's method, Sec. 3) ----------------------------------------------

@dataclass(frozen=True)
class Demand:
    """The force that makes the car follow a cycle, constant over each sample interval.

    `force[i]` acts over [t[i], t[i+1]); positive is traction, negative braking.
    """

    t: np.ndarray  # interval start times; t[-1] is the cycle's end
    force: np.ndarray  # N, one per interval (len(t) - 1)
    power: np.ndarray  # W, peak traction power over each interval (0 when braking)

    @property
    def traction(self) -> np.ndarray:
        return np.maximum(self.force, 0.0)

    @property
    def brake(self) -> np.ndarray:
        return np.maximum(-self.force, 0.0)

    @cached_property
    def _impulse(self) -> np.ndarray:
        """The integral of the demand from t[0] to each t[i]."""
        return np.concatenate([[0.0], np.cumsum(self.force * np.diff(self.t))])

    def average(self, t0: float, t1: float) -> float:
        """The mean of the piecewise-constant demand over [t0, t1] (a feedforward for a step)."""
        j0, j1 = np.interp([t0, t1], self.t, self._impulse)
        return float((j1 - j0) / (t1 - t0))


def demand(cycle: Cycle, body: Body = TABLE1) -> Demand:
    """Eq. 1 solved for the force, F = m a + F_roll + F_aero, on a flat road.

    Over each interval the schedule is the linear ramp u(s) from v_i to v_(i+1), so
    a = (v_(i+1) - v_i) / h, and the force held over the interval is the interval average of
    m a + Cr m g + k u^2, whose mean is k (v_i^2 + v_i v_(i+1) + v_(i+1)^2) / 3. Rolling
    resistance acts whenever the car moves inside the interval; with the car at rest at both ends
    the demand is 0 (static friction holds it).
    """
    v0, v1 = cycle.v[:-1], cycle.v[1:]
    h = np.diff(cycle.t)
    moving = np.maximum(v0, v1) > 0.0
    mean_v2 = (v0 * v0 + v0 * v1 + v1 * v1) / 3.0
    force = np.where(moving, body.m * (v1 - v0) / h + body.Cr * body.m * body.g + body.k * mean_v2,
                     0.0)
    power = np.maximum(force, 0.0) * np.maximum(v0, v1)
    return Demand(cycle.t.copy(), force, power)


def hold(t: np.ndarray, **columns: np.ndarray) -> np.ndarray:
    """A zero-order-hold signal for `simulate_fmu(input=...)`: column[i] over [t[i], t[i+1]).

    fmpy interpolates continuous inputs linearly and treats repeated time points as events,
    taking the value after the event; so each value is written at both ends of its interval.
    The last value is held after t[-1].
    """
    n = len(t)
    names = list(columns)
    for name in names:
        if len(columns[name]) not in (n - 1, n):
            raise ValueError(f"{name}: {len(columns[name])} values for {n} times")
    rows = []
    for i in range(n - 1):
        values = tuple(float(columns[c][i]) for c in names)
        rows.append((float(t[i]),) + values)
        rows.append((float(t[i + 1]),) + values)
    last = tuple(float(columns[c][min(n - 1, len(columns[c]) - 1)]) for c in names)
    rows.append((float(t[-1]),) + last)
    return np.array(rows, dtype=[("time", np.float64)] + [(c, np.float64) for c in names])


def open_loop_inputs(d: Demand) -> np.ndarray:
    """The demand as the FMU's inputs (traction = positive part, brake = negative part)."""
    return hold(d.t, F_traction=d.traction, F_brake=d.brake, theta=np.zeros_like(d.force))


# --- one FMU instance, by variable name ---------------------------------------------------------

class Slave:
    """An initialized FMI 2.0 co-simulation instance through `fmpy.fmi2.FMU2Slave`."""

    def __init__(self, unzipdir, model_description, start_values=None, start_time=0.0,
                 stop_time=None, fmi_call_logger=None, instance_name="validation"):
        from fmpy.fmi2 import FMU2Slave

        md = model_description
        self.variables = {v.name: v for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=instance_name, fmiCallLogger=fmi_call_logger)
        self.fmu.instantiate()
        self.initialize(start_values, start_time, stop_time)

    def initialize(self, start_values=None, start_time=0.0, stop_time=None):
        """Set up an instantiated (or just reset) instance: parameters, experiment,
        initialization with the inputs' values, as verify's `fmu_plant::initialize` does."""
        values = start_values or {}
        self.set(**{n: x for n, x in values.items() if self.variables[n].causality != "input"})
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        self.set(**{n: x for n, x in values.items() if self.variables[n].causality == "input"})
        self.fmu.exitInitializationMode()
        self.time = start_time

    def restart(self, start_values=None, start_time=0.0, stop_time=None):
        """fmi2Terminate, fmi2Reset and `initialize` again: one instance for many runs, as
        fmpy's parameter-variation example reuses its FMU2Slave."""
        self.fmu.terminate()
        self.fmu.reset()
        self.initialize(start_values, start_time, stop_time)

    def _vrs(self, names, kind):
        vrs = []
        for n in names:
            var = self.variables[n]
            if var.type != kind:
                raise TypeError(f"{n} is {var.type}, not {kind}")
            vrs.append(var.valueReference)
        return vrs

    def set(self, **values):
        reals = {n: float(x) for n, x in values.items() if self.variables[n].type == "Real"}
        bools = {n: bool(x) for n, x in values.items() if self.variables[n].type == "Boolean"}
        if reals:
            self.fmu.setReal(self._vrs(reals, "Real"), list(reals.values()))
        if bools:
            self.fmu.setBoolean(self._vrs(bools, "Boolean"), list(bools.values()))

    def get(self, *names):
        """The values of Real variables, in order."""
        return self.fmu.getReal(self._vrs(names, "Real"))

    def get_bool(self, *names):
        return [bool(b) for b in self.fmu.getBoolean(self._vrs(names, "Boolean"))]

    def step(self, h: float, t: float | None = None):
        """fmi2DoStep from t (default: the time reached) by h."""
        t = self.time if t is None else t
        self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        self.time = t + h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


# --- the closed loop, as `vehicle-body verify` and `sweep` run it --------------------------------
#
# A port of crates/vehicle-driver (the driver) and verify's `driver::run` (the loop), operation for
# operation in the same order, so that the same FMU gives the same numbers here and in Rust (the
# sweep's rows agree to round-off). See the Rust crate's documentation for the reasoning.

@dataclass(frozen=True)
class RoadLoad:
    """`vehicle_physics::RoadLoad`: slope force, rolling resistance, drag constant."""

    slope: float  # N, m g sin(theta)
    roll: float  # N, Cr m g max(cos(theta), 0)
    drag_k: float  # kg/m, 1/2 rho_a C_d A_f

    @classmethod
    def of(cls, body: Body, theta: float) -> "RoadLoad":
        sin, cos = (0.0, 1.0) if theta == 0.0 else (math.sin(theta), math.cos(theta))
        mg = body.m * body.g
        return cls(mg * sin, body.Cr * mg * max(cos, 0.0), 0.5 * body.rho_a * body.C_d * body.A_f)

    def mean_over_ramp(self, v0: float, v1: float) -> float:
        return self.roll + self.slope + self.drag_k * (v0 * v0 + v0 * v1 + v1 * v1) / 3.0


class Driver:
    """Feedforward + PI within the limits, with conditional-integration anti-windup
    (crates/vehicle-driver): Kp = m / tau, Ki = Kp / (4 tau), tau = max(1 s, h)."""

    TAU_S = 1.0
    TAU_I_S = 4.0

    def __init__(self, body: Body, theta: float, limits: Limits, h: float):
        tau = max(self.TAU_S, h)
        self.kp = body.m / tau
        self.ki = self.kp / (tau * self.TAU_I_S / self.TAU_S)
        self.m = body.m
        self.road = RoadLoad.of(body, theta)
        self.limits = limits
        self.integral = 0.0

    def command(self, v0: float, v1: float, h: float, v: float):
        """(F_traction, F_brake, binding) for the step [t, t + h]: the schedule's speeds v0 at
        t and v1 at t + h, the measured speed v at t; binding is None, "traction", "power" or
        "brake"."""
        lim = self.limits
        if v0 == 0.0 and v1 == 0.0 and abs(v) < 1e-6:
            self.integral = 0.0
            return 0.0, min(abs(self.road.slope), lim.brake), None
        ff = self.m * ((v1 - v0) / h) + self.road.mean_over_ramp(v0, v1)
        e = v0 - v
        request = ff + self.kp * e + self.integral
        if request >= 0.0:
            cap = lim.power / abs(v) if v != 0.0 else math.inf
            if request <= lim.traction and request <= cap:
                ft, fb, binding = request, 0.0, None
            elif cap < lim.traction:
                ft, fb, binding = cap, 0.0, "power"
            else:
                ft, fb, binding = lim.traction, 0.0, "traction"
        elif -request <= lim.brake:
            ft, fb, binding = 0.0, -request, None
        else:
            ft, fb, binding = 0.0, lim.brake, "brake"
        winding = (binding in ("traction", "power") and e > 0.0) or (binding == "brake" and e < 0.0)
        if not winding:
            cap = max(lim.traction, lim.brake)
            self.integral = min(max(self.integral + self.ki * e * h, -cap), cap)
        return ft, fb, binding


def grid(start: float, end: float, h: float) -> list[float]:
    """The communication points: start + k h, the last step shortened to end on `end`."""
    n = int(max(math.ceil((end - start) / h - 1e-9), 1))
    return [start + k * h for k in range(n)] + [end]


@dataclass
class Trace:
    """One row per communication point: the state at t and the command held over the step
    from t (the last row, at the cycle's end, keeps the last command)."""

    t: list
    v_cycle: list
    v: list
    x: list
    F_traction: list  # applied by the FMU
    F_brake: list
    P_traction: list
    binding: list
    limit_exceeded: list


TRACE_OUTPUTS = ("v", "x", "F_traction_applied", "F_brake_applied", "P_traction")


def closed_loop(slave: "Slave", cycle: Cycle, h: float, body: Body, theta: float,
                limits: Limits, record_flag: bool = False) -> Trace:
    """Drive an initialized `Slave` (at the cycle's start) through `cycle` at step h."""
    driver = Driver(body, theta, limits, h)
    fmu = slave.fmu
    (v_vr,) = slave._vrs(["v"], "Real")
    in_vrs = slave._vrs(["F_traction", "F_brake"], "Real")
    out_vrs = slave._vrs(TRACE_OUTPUTS, "Real")
    flag_vr = slave._vrs(["limit_exceeded"], "Boolean") if record_flag else None
    ts = grid(cycle.start, cycle.end, h)
    tr = Trace(*([] for _ in range(9)))
    binding = None

    def record(t):
        v, x, ft, fb, p = fmu.getReal(out_vrs)
        tr.t.append(t)
        tr.v_cycle.append(cycle.speed_at(t))
        tr.v.append(v)
        tr.x.append(x)
        tr.F_traction.append(ft)
        tr.F_brake.append(fb)
        tr.P_traction.append(p)
        tr.binding.append(binding)
        tr.limit_exceeded.append(bool(fmu.getBoolean(flag_vr)[0]) if record_flag else False)

    for k in range(len(ts) - 1):
        t = ts[k]
        dt = ts[k + 1] - t
        v = fmu.getReal([v_vr])[0]
        ft, fb, binding = driver.command(cycle.speed_at(t), cycle.speed_at(t + dt), dt, v)
        fmu.setReal(in_vrs, [ft, fb])
        record(t)
        fmu.doStep(currentCommunicationPoint=t, communicationStepSize=dt)
    record(cycle.end)
    return tr


@dataclass
class ClosedLoop:
    """The record of a closed-loop run as arrays, one entry per communication point."""

    cycle: Cycle
    step: float
    t: np.ndarray
    v: np.ndarray
    reference: np.ndarray
    F_traction: np.ndarray  # F_traction_applied over the step from t
    F_brake: np.ndarray
    P_traction: np.ndarray
    limit_exceeded: np.ndarray

    @property
    def error(self) -> np.ndarray:
        return self.v - self.reference

    @property
    def rms_error(self) -> float:
        return float(np.sqrt(np.mean(self.error ** 2)))

    @property
    def max_error(self) -> float:
        return float(np.max(np.abs(self.error)))

    @property
    def epa_violations(self) -> int:
        return int(np.count_nonzero(epa_violations(self.cycle, self.t, self.v)))


def drive(unzipdir, model_description, cycle: Cycle, step: float = 0.1,
          body: Body = TABLE1, limits: Limits = LIMITS, start_values=None) -> ClosedLoop:
    """Drive the FMU through a cycle with `Driver`, stepping `FMU2Slave` by `step`.

    The FMU's limit parameters are set to `limits`, so that its limit_exceeded flag judges the
    same limits as the driver."""
    start = {"F_traction_max": limits.traction, "F_brake_max": limits.brake,
             "P_traction_max": limits.power, **(start_values or {})}
    with Slave(unzipdir, model_description, start_values=start,
               start_time=cycle.start, stop_time=cycle.end) as fmu:
        tr = closed_loop(fmu, cycle, step, body, 0.0, limits, record_flag=True)
    arr = np.array
    return ClosedLoop(cycle, step, arr(tr.t), arr(tr.v), arr(tr.v_cycle), arr(tr.F_traction),
                      arr(tr.F_brake), arr(tr.P_traction), arr(tr.limit_exceeded))


def rate(cycle: Cycle, tr: Trace) -> dict:
    """The closed loop's figures, as verify's `rate_trace` computes them (same order of
    operations): tracking errors (km/h), the EPA check, applied peaks, binding times, distance."""
    n = len(tr.t)
    sq, max_e = 0.0, 0.0
    for v, vc in zip(tr.v, tr.v_cycle):
        e = v - vc
        sq += e * e
        if abs(e) > max_e or math.isnan(e):
            max_e = abs(e)

    def peak(xs):
        best = 0.0
        for x in xs:
            if x > best:
                best = x
        return best

    binding = {"traction": 0.0, "power": 0.0, "brake": 0.0}
    for k in range(n - 1):
        if tr.binding[k] is not None:
            binding[tr.binding[k]] += tr.t[k + 1] - tr.t[k]
    epa = epa_check(cycle, tr.t, tr.v)
    return {
        "rms_error_kmh": math.sqrt(sq / n) * 3.6,
        "max_error_kmh": max_e * 3.6,
        "epa_violations": epa["violations"],
        "epa_violation_time_s": epa["total_time_s"],
        "epa_min_margin_kmh": epa["min_margin_mps"] * 3.6,
        "applied_peak_traction_N": peak(tr.F_traction),
        "applied_peak_brake_N": peak(tr.F_brake),
        "applied_peak_power_W": peak(tr.P_traction),
        "binding_traction_s": binding["traction"],
        "binding_power_s": binding["power"],
        "binding_brake_s": binding["brake"],
        "distance_m": tr.x[-1] - tr.x[0],
    }


def demand_peaks(cycle: Cycle, body: Body, theta: float = 0.0) -> dict:
    """The exact peaks of the demand F = m a + F_roll + F_aero + F_slope over the cycle's linear
    interpolant (verify's `demand::summarize`): traction and brake force (N) and traction power
    (W) at the interval ends, standing intervals excluded."""
    rl = RoadLoad.of(body, theta)
    ts, vs = cycle._lists
    trac = brake = power = 0.0
    for i in range(1, len(ts)):
        t0, t1, v0, v1 = ts[i - 1], ts[i], vs[i - 1], vs[i]
        if v0 == 0.0 and v1 == 0.0:
            continue
        a = (v1 - v0) / (t1 - t0)
        c = body.m * a + rl.roll + rl.slope
        f0 = c + rl.drag_k * v0 * v0
        f1 = c + rl.drag_k * v1 * v1
        trac = max(trac, f0, f1)
        brake = max(brake, -f0, -f1)
        power = max(power, f0 * v0, f1 * v1)
    return {"traction": trac, "brake": brake, "power": power}


# --- the EPA speed tolerance ----------------------------------------------------------------------

def window_extremes(cycle: Cycle, a: float, b: float) -> tuple[float, float]:
    """Min and max of the schedule's interpolant over [a, b] cut to the cycle: at the window's
    ends or at the samples inside it (verify's `epa::window_extremes`)."""
    ts, vs = cycle._lists
    a = max(a, ts[0])
    b = max(min(b, ts[-1]), a)
    va, vb = cycle.speed_at(a), cycle.speed_at(b)
    lo, hi = min(va, vb), max(va, vb)
    i = bisect.bisect_right(ts, a)
    while i < len(ts) and ts[i] < b:
        lo, hi = min(lo, vs[i]), max(hi, vs[i])
        i += 1
    return lo, hi


def epa_band(cycle: Cycle, t, speed_tol: float = EPA_SPEED_TOL, time_tol: float = EPA_TIME_TOL):
    """The speed band allowed at times t: [min r - 2 mph, max r + 2 mph] over [t - 1 s, t + 1 s]
    of the schedule r, linear between samples (arrays lo, hi)."""
    ext = [window_extremes(cycle, ti - time_tol, ti + time_tol) for ti in np.asarray(t).tolist()]
    lo = np.array([e[0] for e in ext]).reshape(np.shape(t))
    hi = np.array([e[1] for e in ext]).reshape(np.shape(t))
    return lo - speed_tol, hi + speed_tol


def epa_check(cycle: Cycle, t, v) -> dict:
    """verify's `epa::check`: the number of excursions (maximal runs of samples outside the
    band), their total time (each sample stands for the cell half-way to its neighbours) and the
    smallest margin to the band, m/s (negative: outside)."""
    t, v = list(t), list(v)
    n = len(t)
    lo, hi = epa_band(cycle, t)
    violations, total, min_margin, inside = 0, 0.0, math.inf, True
    for i in range(n):
        margin = min(v[i] - lo[i], hi[i] - v[i])
        if margin < min_margin or math.isnan(margin):
            min_margin = margin
        if margin >= 0.0:
            inside = True
            continue
        if inside:
            violations += 1
            inside = False
        total += 0.5 * (t[min(i + 1, n - 1)] - t[max(i - 1, 0)])
    return {"violations": violations, "total_time_s": total, "min_margin_mps": min_margin}


def epa_violations(cycle: Cycle, t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A mask of the times at which the speed leaves the EPA band."""
    lo, hi = epa_band(cycle, t)
    v = np.asarray(v)
    return ~((v >= lo) & (v <= hi))


# --- the per-cycle verdict and plot ---------------------------------------------------------------

@dataclass(frozen=True)
class Verdict:
    """The paper's verification for one cycle, plus the closed-loop tracking."""

    cycle: str
    demand_traction: float
    demand_brake: float
    demand_power: float
    rms_error: float
    max_error: float
    epa_violations: int
    applied_traction: float
    applied_brake: float
    applied_power: float
    limit_flagged: int
    limits: Limits = LIMITS

    @property
    def failures(self) -> list[str]:
        lim = self.limits
        out = []
        if self.demand_traction > lim.traction:
            out.append(f"demand traction {self.demand_traction:.0f} N > {lim.traction:.0f} N")
        if self.demand_brake > lim.brake:
            out.append(f"demand brake {self.demand_brake:.0f} N > {lim.brake:.0f} N")
        if self.demand_power > lim.power:
            out.append(f"demand power {self.demand_power:.0f} W > {lim.power:.0f} W")
        if self.applied_traction > lim.traction:
            out.append(f"applied traction {self.applied_traction:.0f} N > {lim.traction:.0f} N")
        if self.applied_brake > lim.brake:
            out.append(f"applied brake {self.applied_brake:.0f} N > {lim.brake:.0f} N")
        if self.applied_power > lim.power:
            out.append(f"applied power {self.applied_power:.0f} W > {lim.power:.0f} W")
        if self.limit_flagged:
            out.append(f"limit_exceeded set at {self.limit_flagged} points")
        if self.epa_violations:
            out.append(f"{self.epa_violations} points outside the EPA tolerance")
        return out

    @property
    def passed(self) -> bool:
        return not self.failures


def verdict(d: Demand, run: ClosedLoop, limits: Limits = LIMITS) -> Verdict:
    return Verdict(run.cycle.name, float(d.traction.max()), float(d.brake.max()),
                   float(d.power.max()), run.rms_error, run.max_error, run.epa_violations,
                   float(run.F_traction.max()), float(run.F_brake.max()),
                   float(run.P_traction.max()), int(np.count_nonzero(run.limit_exceeded)),
                   limits)


TABLE_HEADER = (f"{'cycle':<12} {'Ft dem N':>9} {'Fb dem N':>9} {'P dem kW':>9} "
                f"{'RMS m/s':>9} {'max m/s':>9} {'EPA viol':>8} {'Ft app N':>9} "
                f"{'Fb app N':>9} {'P app kW':>9}  verdict")


def table_row(r: Verdict) -> str:
    return (f"{r.cycle:<12} {r.demand_traction:9.1f} {r.demand_brake:9.1f} "
            f"{r.demand_power / 1e3:9.2f} {r.rms_error:9.2e} {r.max_error:9.2e} "
            f"{r.epa_violations:8d} {r.applied_traction:9.1f} {r.applied_brake:9.1f} "
            f"{r.applied_power / 1e3:9.2f}  {'PASS' if r.passed else 'FAIL'}")


def plot_cycle(d: Demand, run: ClosedLoop, path, limits: Limits = LIMITS) -> None:
    """Speed (cycle vs FMU, EPA band), speed error, forces (demand, applied, limits) to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax1, ax2, ax3) = plt.subplots(3, 1, sharex=True, figsize=(11, 8),
                                        gridspec_kw={"height_ratios": [3, 1, 3]})
    lo, hi = epa_band(run.cycle, run.t)
    ax1.fill_between(run.t, lo * 3.6, hi * 3.6, color="0.85",
                     label="EPA tolerance (±2 mph, ±1 s)")
    ax1.plot(run.cycle.t, run.cycle.v * 3.6, "k-", lw=1.0, label="cycle")
    ax1.plot(run.t, run.v * 3.6, "C0--", lw=1.0, label=f"FMU, closed loop (h = {run.step} s)")
    ax1.set_ylabel("speed (km/h)")
    ax1.set_title(f"{run.cycle.name}: VehicleBody FMU driven through the cycle")
    ax1.legend(loc="upper right", fontsize=8)
    ax2.plot(run.t, run.error, "C0", lw=0.6)
    ax2.set_ylabel("v - cycle (m/s)")
    ax3.step(d.t[:-1], d.force, where="post", color="0.6", lw=2.0, label="demand (Python)")
    # The applied force recorded at t acted over the step that ends at t.
    ax3.step(run.t, run.F_traction - run.F_brake, where="pre", color="C0", lw=0.7,
             label="applied by the FMU (closed loop)")
    ax3.axhline(limits.traction, color="C3", ls="--", lw=1.0,
                label=f"traction limit {limits.traction:.0f} N")
    ax3.axhline(-limits.brake, color="C1", ls="--", lw=1.0,
                label=f"brake limit {limits.brake:.0f} N")
    ax3.set_ylabel("force (N): traction > 0, brake < 0")
    ax3.set_xlabel("time (s)")
    ax3.legend(loc="lower right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
