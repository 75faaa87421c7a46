"""The shared pieces of the fmpy validation, used by the tests and by `run_cycles.py`.

One piece of code per idea:

* `read_cycle`: the three drive cycles of `cycles/` (1 Hz speed schedules);
* `demand`: the force the driver feeds forward, held over each sample interval;
* `demand_peaks`: the demand's peaks read the two ways `vehicle-body verify` reads them (exact
  over the interpolant, and at the 1 Hz samples): one definition, written again here in Python
  and held equal to verify's by `test_summary.py`;
* `judge`: verify's verdict (fail on leaving the EPA tolerance or when the car cannot drive; a
  demand peak over a limit is a `limit_exceeded` finding, a failure only with `strict`);
* `hold`: a zero-order-hold input signal in the form `fmpy.simulate_fmu` expects;
* `Slave`: one `fmpy.fmi2.FMU2Slave` instance, driven by name (set, doStep, get);
* `Driver` and `drive`: a closed-loop driver (feedforward + PI with anti-windup, force limits);
* `epa_band` and `epa_violations`: the EPA speed tolerance, +-2 mph within +-1 s of the schedule.

Only fmpy, numpy and (in `plot_cycle`) matplotlib are used.
"""
from __future__ import annotations

import csv
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from closed_form import Body

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent


def _cycles_dir() -> Path | None:
    """Where the drive cycles are: $VEHICLE_BODY_CYCLES, a `cycles/` beside these files (a copy of
    the suite outside the repo), or the repo's `cycles/`."""
    import os

    for d in (os.environ.get("VEHICLE_BODY_CYCLES"), HERE / "cycles", ROOT / "cycles"):
        if d and (Path(d) / "udds.csv").is_file():
            return Path(d)
    return None


CYCLES_DIR = _cycles_dir()


class CycleNotFound(FileNotFoundError):
    """A built-in cycle's CSV is not where `_cycles_dir` looks (the suite's conftest turns this
    into a skip with the reason)."""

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

    def speed(self, t) -> np.ndarray:
        """The schedule's speed at t (linear interpolation, held outside the cycle)."""
        return np.interp(t, self.t, self.v)


def read_cycle(name_or_path) -> Cycle:
    """Read a cycle CSV of `cycles/` (columns `time_s`, `speed_kmh`, ...) by name or path."""
    path = Path(name_or_path)
    if not path.exists():
        if str(name_or_path) not in CYCLES:
            raise FileNotFoundError(f"{name_or_path}: no such file and no built-in cycle "
                                    f"({', '.join(CYCLES)})")
        if CYCLES_DIR is None:
            raise CycleNotFound(f"the drive cycles are not here: copy the repo's cycles/ next "
                                f"to {HERE.name}/ or set VEHICLE_BODY_CYCLES")
        path = CYCLES_DIR / CYCLES[str(name_or_path)]
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    try:
        t = np.array([float(r["time_s"]) for r in rows])
        v = np.array([float(r["speed_kmh"]) for r in rows]) * KMH
    except (KeyError, ValueError, TypeError) as e:
        raise ValueError(f"{path}: needs numeric columns time_s and speed_kmh ({e})") from e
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


def demand(cycle: Cycle, body: Body = TABLE1, theta: float = 0.0) -> Demand:
    """Eq. 1 solved for the force, F = m a + F_roll + F_slope + F_aero: the driver's feedforward.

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
    resist = body.Cr * body.m * body.g * np.cos(theta) + body.m * body.g * np.sin(theta)
    force = np.where(moving, body.m * (v1 - v0) / h + resist + body.k * mean_v2, 0.0)
    power = np.maximum(force, 0.0) * np.maximum(v0, v1)
    return Demand(cycle.t.copy(), force, power)


@dataclass(frozen=True)
class Peak:
    """A demand peak (N or W, >= 0) and its time (s)."""

    value: float
    t: float


@dataclass(frozen=True)
class DemandPeaks:
    """The demand's peaks read two ways, as `vehicle-body verify` reads them.

    `exact`: over the cycle's linear interpolant. On each interval the acceleration is the
    constant slope and F = m a + F_roll + F_slope + k v^2 is monotone in t, so its extremes are the
    one-sided limits at the interval's ends; every interval contributes both ends.
    `sample`: the paper's method, F at each 1 Hz sample with the backward difference (the slope of
    the interval ending there; sample 0 takes the first interval's), as a Simulink Derivative
    block on the table sees it. Never above `exact`. An interval standing at both ends needs no
    force. Ties go to the earliest time; a peak never reached is 0 at the cycle's start.
    """

    traction: Peak
    brake: Peak
    power: Peak
    traction_sample: Peak
    brake_sample: Peak
    power_sample: Peak
    roll: float  # Cr m g cos(theta) while moving, N
    slope: float  # m g sin(theta) while moving, N


def _peak(values: np.ndarray, times: np.ndarray, t_start: float) -> Peak:
    i = int(np.argmax(values))  # the first of equal maxima: the earliest
    if not values[i] > 0.0:
        if np.isnan(values).any():
            j = int(np.argmax(np.isnan(values)))
            return Peak(float("nan"), float(times[j]))
        return Peak(0.0, t_start)
    return Peak(float(values[i]), float(times[i]))


def demand_peaks(cycle: Cycle, body: Body = TABLE1, theta: float = 0.0) -> DemandPeaks:
    """verify's two demand readings (crates/vehicle-verify/src/demand.rs) for `body` on slope
    `theta` (rad): see `DemandPeaks`."""
    t, v = cycle.t, cycle.v
    m = body.m
    roll = body.Cr * m * body.g * np.cos(theta)
    slope = m * body.g * np.sin(theta)
    v0, v1, t0, t1 = v[:-1], v[1:], t[:-1], t[1:]
    moving = ~((v0 == 0.0) & (v1 == 0.0))
    c = m * (v1 - v0) / (t1 - t0) + roll + slope
    f0 = np.where(moving, c + body.k * v0 * v0, 0.0)
    f1 = np.where(moving, c + body.k * v1 * v1, 0.0)
    # Exact: both ends of every interval, in time order (start before end).
    f = np.column_stack([f0, f1]).ravel()
    p = np.column_stack([f0 * v0, f1 * v1]).ravel()
    ft = np.column_stack([t0, t1]).ravel()
    # Samples: sample 0 sees the first interval, sample i >= 1 the interval ending at it.
    fs = np.concatenate([f0[:1], f1])
    ps = np.concatenate([f0[:1] * v0[:1], f1 * v1])
    start = float(t[0])
    return DemandPeaks(_peak(f, ft, start), _peak(-f, ft, start), _peak(p, ft, start),
                       _peak(fs, t, start), _peak(-fs, t, start), _peak(ps, t, start),
                       float(roll), float(slope))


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
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.set(**(start_values or {}))
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.time = start_time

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


# --- parameters, as the FMU holds them -------------------------------------------------------------

class UsageError(ValueError):
    """Bad input: an unknown variable, a value that does not parse (exit status 2)."""


#: The inputs the closed loop's driver owns.
DRIVEN_INPUTS = ("F_traction", "F_brake")


@dataclass(frozen=True)
class Resolved:
    """`--set` applied to the FMU, and the parameters read back from it (as verify does)."""

    start_values: dict
    body: Body
    limits: Limits
    theta: float
    values: dict  # every parameter and theta as the FMU holds them


def parse_sets(model_description, sets) -> dict:
    """`NAME=VALUE` pairs parsed as each variable's type; only parameters and `theta`."""
    variables = {v.name: v for v in model_description.modelVariables}
    out = {}
    for text in sets:
        name, sep, value = text.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name:
            raise UsageError(f"--set {text!r}: not NAME=VALUE")
        var = variables.get(name)
        if var is None:
            raise UsageError(f'--set: the FMU has no variable named "{name}"')
        if name in DRIVEN_INPUTS or var.causality not in ("parameter", "input"):
            raise UsageError(f"--set {name}: cannot be set (the driver commands it, or it is "
                             f"not a parameter)")
        try:
            if var.type == "Real":
                out[name] = float(value)
            elif var.type in ("Integer", "Enumeration"):
                out[name] = int(value)
            elif var.type == "Boolean":
                if value.lower() not in ("true", "false", "1", "0"):
                    raise ValueError(value)
                out[name] = value.lower() in ("true", "1")
            else:
                out[name] = value
        except ValueError:
            raise UsageError(f'--set {name}={value}: "{value}" is not a valid {var.type} value '
                             f"for {name}") from None
    return out


def resolve(unzipdir, model_description, start_values: dict) -> Resolved:
    """Applies `start_values` to a probe instance and reads back what the demand and the driver
    need, so that they use exactly the FMU's values."""
    md = model_description
    with Slave(unzipdir, md, start_values=start_values, instance_name="resolve") as fmu:
        names = [v.name for v in md.modelVariables
                 if (v.causality == "parameter" or v.name == "theta")
                 and v.type in ("Real", "Boolean")]
        values = {}
        for n in names:
            if fmu.variables[n].type == "Real":
                values[n] = float(fmu.get(n)[0])
            else:
                values[n] = fmu.get_bool(n)[0]
    body = Body(m=values["m"], g=values["g"], Cr=values["Cr"], rho_a=values["rho_a"],
                A_f=values["A_f"], C_d=values["C_d"])
    limits = Limits(values["F_traction_max"], values["F_brake_max"], values["P_traction_max"])
    return Resolved(dict(start_values), body, limits, values["theta"], values)


# --- the closed-loop driver ---------------------------------------------------------------------

@dataclass
class Driver:
    """Feedforward from the demand plus PI on the speed error, within the force limits.

    u = F_ff + Kp e + I, with e = r(t) - v(t) the speed error at the start of the step and
    F_ff the demand averaged over the step. Kp = m / tau removes the error with a time constant
    tau; Ti is the integral time. Anti-windup by conditional integration: the integral does not
    grow while the command is saturated in the direction the error pushes it. Traction is limited
    to min(F_max, P_max / v_up), with v_up = v + h (F_max - Cr m g) / m an upper bound of the speed
    at the end of the step, so that traction power stays below P_max during the whole step;
    braking is limited to the brake tester's value. While the schedule stands still the driver
    holds the car with the brake and resets the integral.
    """

    body: Body
    limits: Limits
    demand: Demand
    schedule: Cycle
    tau: float = 0.5  # s
    Ti: float = 5.0  # s
    hold_brake: float = 500.0  # N
    integral: float = field(default=0.0, init=False)
    #: The limit that cut the last command: "none", "traction", "power" or "brake".
    binding: str = field(default="none", init=False)

    def command(self, t: float, h: float, v: float) -> tuple[float, float]:
        """(F_traction, F_brake) to hold over [t, t + h], given the speed v at t."""
        b, lim = self.body, self.limits
        r0, r1 = self.schedule.speed([t, t + h])
        self.binding = "none"
        if r0 == 0.0 and r1 == 0.0 and v <= 0.0:
            self.integral = 0.0
            return 0.0, self.hold_brake
        kp = b.m / self.tau
        e = r0 - v
        v_up = max(v, 0.0) + h * max(lim.traction - b.Cr * b.m * b.g, 0.0) / b.m
        traction_max = min(lim.traction, lim.power / v_up) if v_up > 0.0 else lim.traction
        ff = self.demand.average(t, t + h)
        u = ff + kp * e + self.integral
        saturated_up = u >= traction_max and e > 0.0
        saturated_down = u <= -lim.brake and e < 0.0
        if not (saturated_up or saturated_down):
            self.integral += kp * e * h / self.Ti
            u = ff + kp * e + self.integral
        if r1 == 0.0 and r0 == 0.0:
            u = min(u, -self.hold_brake)
        if u >= 0.0:
            if u > traction_max:
                self.binding = "traction" if traction_max >= lim.traction else "power"
            return min(u, traction_max), 0.0
        if -u > lim.brake:
            self.binding = "brake"
        return 0.0, min(-u, lim.brake)


@dataclass
class ClosedLoop:
    """The record of a closed-loop run, one entry per communication point."""

    cycle: Cycle
    step: float
    t: np.ndarray
    v: np.ndarray
    reference: np.ndarray
    F_traction: np.ndarray  # F_traction_applied of the step ending at t (0 at t = 0)
    F_brake: np.ndarray
    P_traction: np.ndarray
    limit_exceeded: np.ndarray
    binding: np.ndarray  # the limit that cut the command over [t[k], t[k+1]) (len(t) - 1)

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

    def binding_time(self, limit: str, around: float | None = None) -> float:
        """Seconds the driver's command was cut by `limit` (within +-2 s of `around`)."""
        t0, t1 = self.t[:-1], self.t[1:]
        if around is not None:
            t0, t1 = np.maximum(t0, around - 2.0), np.minimum(t1, around + 2.0)
        return float(np.sum(np.where(self.binding == limit, np.maximum(t1 - t0, 0.0), 0.0)))


def drive(unzipdir, model_description, cycle: Cycle, step: float = 0.1,
          body: Body = TABLE1, limits: Limits = LIMITS, start_values=None,
          theta: float = 0.0) -> ClosedLoop:
    """Drive the FMU through a cycle with `Driver`, stepping `FMU2Slave` by `step`.

    The FMU's limit parameters are set to `limits`, so that its limit_exceeded flag judges the
    same limits as the driver."""
    n = int(round(cycle.duration / step))
    if abs(n * step - cycle.duration) > 1e-9 * cycle.duration:
        raise ValueError(f"step {step} does not divide the cycle's {cycle.duration} s")
    d = demand(cycle, body, theta)
    driver = Driver(body, limits, d, cycle)
    t = cycle.t[0] + step * np.arange(n + 1)
    t[-1] = cycle.t[-1]
    v = np.zeros(n + 1)
    ft, fb, p = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    exceeded = np.zeros(n + 1, dtype=bool)
    binding = np.full(n, "none", dtype=object)
    start = {"F_traction_max": limits.traction, "F_brake_max": limits.brake,
             "P_traction_max": limits.power, **(start_values or {})}
    with Slave(unzipdir, model_description, start_values=start,
               start_time=t[0], stop_time=t[-1]) as fmu:
        v[0] = fmu.get("v")[0]
        for k in range(n):
            traction, brake = driver.command(t[k], t[k + 1] - t[k], v[k])
            binding[k] = driver.binding
            fmu.set(F_traction=traction, F_brake=brake)
            fmu.step(t[k + 1] - t[k], t[k])
            v[k + 1], ft[k + 1], fb[k + 1], p[k + 1] = fmu.get(
                "v", "F_traction_applied", "F_brake_applied", "P_traction")
            exceeded[k + 1] = fmu.get_bool("limit_exceeded")[0]
    return ClosedLoop(cycle, step, t, v, cycle.speed(t), ft, fb, p, exceeded, binding)


# --- the EPA speed tolerance ----------------------------------------------------------------------

def epa_band(cycle: Cycle, t: np.ndarray,
             speed_tol: float = EPA_SPEED_TOL, time_tol: float = EPA_TIME_TOL):
    """The speed band allowed at times t: [min r - 2 mph, max r + 2 mph] over [t - 1 s, t + 1 s].

    r is the schedule, linear between samples, so its extremes over a window are at the window's
    ends or at the samples inside it. Windows are cut to the cycle's duration.
    """
    t = np.asarray(t, dtype=float)
    lo_t = np.clip(t - time_tol, cycle.t[0], cycle.t[-1])
    hi_t = np.clip(t + time_tol, cycle.t[0], cycle.t[-1])
    ends = np.stack([cycle.speed(lo_t), cycle.speed(hi_t)])
    lo, hi = ends.min(axis=0), ends.max(axis=0)
    first = np.searchsorted(cycle.t, lo_t, side="left")
    last = np.searchsorted(cycle.t, hi_t, side="right")  # samples first .. last-1 are inside
    for j in range(int(np.max(last - first, initial=0))):
        idx = np.minimum(first + j, len(cycle.t) - 1)
        inside = first + j < last
        lo = np.where(inside, np.minimum(lo, cycle.v[idx]), lo)
        hi = np.where(inside, np.maximum(hi, cycle.v[idx]), hi)
    return lo - speed_tol, hi + speed_tol


def epa_violations(cycle: Cycle, t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A mask of the times at which the speed leaves the EPA band."""
    lo, hi = epa_band(cycle, t)
    v = np.asarray(v)
    return (v < lo) | (v > hi)


# --- the per-cycle verdict (verify's definition) and plot -------------------------------------------

#: (kind, attribute of DemandPeaks, attribute of Limits, unit key of the finding)
_LIMIT_CHECKS = (("traction", "traction", "traction", "N"), ("brake", "brake", "brake", "N"),
                 ("power", "power", "power", "W"))


@dataclass(frozen=True)
class Judgement:
    """A cycle's verdict as `vehicle-body verify` defines it (crates/vehicle-verify/src/verdict.rs).

    Fails when the closed loop leaves the EPA tolerance or the car cannot drive at all (rolling
    resistance and slope reach the traction limit; a speed or demand that is not finite). A demand
    peak (the exact reading) above a limit is a `limit_exceeded` finding; with `strict` it fails
    the cycle too."""

    cycle: str
    verdict: str  # "pass" or "fail"
    findings: list
    reasons: list
    peaks: DemandPeaks
    run: ClosedLoop

    @property
    def passed(self) -> bool:
        return self.verdict == "pass"


def judge(peaks: DemandPeaks, run: ClosedLoop, limits: Limits = LIMITS,
          strict: bool = False) -> Judgement:
    findings, reasons = [], []
    for kind, attr, lim_attr, unit in _LIMIT_CHECKS:
        peak, limit = getattr(peaks, attr), getattr(limits, lim_attr)
        if not np.isfinite(peak.value):
            reasons.append(f"cannot drive: the {kind} demand is {peak.value}, not a finite number")
            continue
        if peak.value <= limit:
            continue
        by = peak.value - limit
        finding = {"kind": "limit_exceeded", "limit": kind, f"peak_{unit}": peak.value,
                   f"limit_{unit}": limit, f"by_{unit}": by, "by_pct": 100.0 * by / limit,
                   "t_s": peak.t, "binding_s": run.binding_time(kind),
                   "binding_near_peak_s": run.binding_time(kind, peak.t)}
        scale, shown = (1e-3, "kW") if unit == "W" else (1.0, "N")
        finding["message"] = (f"demand peak {kind} {peak.value * scale:.1f} {shown} exceeds the "
                              f"{limit * scale:.1f} {shown} limit by {by * scale:.1f} {shown} "
                              f"at t = {peak.t:g} s")
        findings.append(finding)
        if strict:
            reasons.append(f"--strict: {finding['message']}")
    standstill = peaks.roll + peaks.slope
    if standstill >= limits.traction:
        reasons.append(f"cannot drive: rolling resistance and slope, {standstill:.0f} N, reach the "
                       f"{limits.traction:.0f} N traction limit")
    if not np.isfinite(run.max_error):
        reasons.append("cannot drive: the closed loop's speed is not a finite number")
    if run.epa_violations:
        reasons.append(f"closed loop: {run.epa_violations} points outside the EPA tolerance "
                       f"(+-2 mph within +-1 s)")
    return Judgement(run.cycle.name, "fail" if reasons else "pass", findings, reasons, peaks, run)


def peaks_json(peaks: DemandPeaks) -> dict:
    """`DemandPeaks` under summary.json's `demand` keys."""
    out = {"rolling_resistance_N": peaks.roll, "slope_force_N": peaks.slope}
    for name, unit in (("traction", "N"), ("brake", "N"), ("power", "W")):
        for suffix in ("", "_sample"):
            p = getattr(peaks, name + suffix)
            out[f"peak_{name}{suffix}_{unit}"] = p.value
            out[f"peak_{name}{suffix}_t_s"] = p.t
    return out


def judgement_json(j: Judgement) -> dict:
    """One cycle as in summary.json's `cycles.<name>`: the keys both implementations compute."""
    r = j.run
    return {"verdict": j.verdict, "findings": j.findings, "reasons": j.reasons,
            "demand": peaks_json(j.peaks),
            "closed_loop": {"step_s": r.step, "rms_error_kmh": r.rms_error * 3.6,
                            "max_error_kmh": r.max_error * 3.6,
                            "epa_violation_points": r.epa_violations,
                            "peak_traction_N": float(r.F_traction.max()),
                            "peak_brake_N": float(r.F_brake.max()),
                            "peak_power_W": float(r.P_traction.max())}}


TABLE_HEADER = (f"{'cycle':<12} {'Ft dem N':>9} {'sampled':>9} {'Fb dem N':>9} {'P dem kW':>9} "
                f"{'RMS m/s':>9} {'max m/s':>9} {'EPA viol':>8} {'Ft app N':>9} "
                f"{'Fb app N':>9}  verdict")


def table_row(j: Judgement) -> str:
    p, r = j.peaks, j.run
    return (f"{j.cycle:<12} {p.traction.value:9.1f} {p.traction_sample.value:9.1f} "
            f"{p.brake.value:9.1f} {p.power.value / 1e3:9.2f} {r.rms_error:9.2e} "
            f"{r.max_error:9.2e} {r.epa_violations:8d} {float(r.F_traction.max()):9.1f} "
            f"{float(r.F_brake.max()):9.1f}  {j.verdict}")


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
