"""The shared pieces of the fmpy validation, used by the tests and by `run_cycles.py`.

One piece of code per idea:

* `read_cycle`: the three drive cycles of `cycles/` (1 Hz speed schedules);
* `demand`: the paper's force demand, computed here in Python, independently of the Rust code;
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

    def speed(self, t) -> np.ndarray:
        """The schedule's speed at t (linear interpolation, held outside the cycle)."""
        return np.interp(t, self.t, self.v)


def read_cycle(name_or_path) -> Cycle:
    """Read a cycle CSV of `cycles/` (columns `time_s`, `speed_kmh`, ...) by name or path."""
    path = Path(name_or_path)
    if not path.exists():
        path = CYCLES_DIR / CYCLES[str(name_or_path)]
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    t = np.array([float(r["time_s"]) for r in rows])
    v = np.array([float(r["speed_kmh"]) for r in rows]) * KMH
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

    def command(self, t: float, h: float, v: float) -> tuple[float, float]:
        """(F_traction, F_brake) to hold over [t, t + h], given the speed v at t."""
        b, lim = self.body, self.limits
        r0, r1 = self.schedule.speed([t, t + h])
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
            return min(u, traction_max), 0.0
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
    n = int(round(cycle.duration / step))
    if abs(n * step - cycle.duration) > 1e-9 * cycle.duration:
        raise ValueError(f"step {step} does not divide the cycle's {cycle.duration} s")
    d = demand(cycle, body)
    driver = Driver(body, limits, d, cycle)
    t = cycle.t[0] + step * np.arange(n + 1)
    t[-1] = cycle.t[-1]
    v = np.zeros(n + 1)
    ft, fb, p = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    exceeded = np.zeros(n + 1, dtype=bool)
    start = {"F_traction_max": limits.traction, "F_brake_max": limits.brake,
             "P_traction_max": limits.power, **(start_values or {})}
    with Slave(unzipdir, model_description, start_values=start,
               start_time=t[0], stop_time=t[-1]) as fmu:
        v[0] = fmu.get("v")[0]
        for k in range(n):
            traction, brake = driver.command(t[k], t[k + 1] - t[k], v[k])
            fmu.set(F_traction=traction, F_brake=brake)
            fmu.step(t[k + 1] - t[k], t[k])
            v[k + 1], ft[k + 1], fb[k + 1], p[k + 1] = fmu.get(
                "v", "F_traction_applied", "F_brake_applied", "P_traction")
            exceeded[k + 1] = fmu.get_bool("limit_exceeded")[0]
    return ClosedLoop(cycle, step, t, v, cycle.speed(t), ft, fb, p, exceeded)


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
