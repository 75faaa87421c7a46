"""The FMU's Model Exchange interface through fmpy: the host integrates the hybrid model (states x,
v and the six energies E_*, one event indicator for stops and breakaways) and must follow the
Co-Simulation's closed form to its own tolerance, energies included, and locate the stops where
the closed form puts them.

The references: the FMU's Co-Simulation (equal to the Python closed form to round-off, see
test_cycles.py and test_fmi.py) for the drive cycles, and the Python closed form (closed_form.py,
no code shared with the FMU) for the stops, roll-backs and breakaways.
"""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import closed_form as cf
import vehicle as V

#: CVode's relative tolerance for the comparisons (fmpy's absolute tolerance is rtol times the
#: states' nominals, 1 here).
RTOL = 1e-8

#: How far CVode at RTOL may drift from the closed form over a whole cycle, relative to the peak
#: speed (v) and the distance driven (x). The error is CVode's: it shrinks with the tolerance
#: (WLTC class 2, max |dv|: 3.3e-5 m/s at 1e-8, 5.9e-6 at 1e-9, 4.8e-7 at 1e-10), and every 1 Hz
#: input change restarts the solver at order 1, so it accumulates over the cycle. With the two
#: states x and v it was at 1e-8: v 7.9e-7, 7.6e-7, 9.5e-7 and x 7.5e-7, 5.5e-7, 1.12e-6 (UDDS,
#: HWFET, WLTC class 2). With the six energies as states too (eight states), observed: v 9.9e-7,
#: 1.02e-6, 1.16e-6 and x 4.3e-7, 4.7e-7, 7.9e-7. CVode's error test is a root mean square
#: over all the states, so the energies (pure integrals, their own errors small against their
#: magnitude) let it take longer steps in v: v is up to 1.35x further off, x closer. The
#: states' nominals do not change this (tried: 1e-6 to 1e6 for the energies, 0.1 for v).
V_REL = 1.25e-6
X_REL = 1e-6

#: The energies E_* (states under Model Exchange, their derivatives the powers P_*) against the
#: Co-Simulation's exact integrals, relative to each energy's largest magnitude over the cycle.
#: Observed at 1e-8: at most 8.8e-6 (UDDS's E_aero), 5.2e-6 (E_brake), 3.3e-6 (E_traction).
E_REL = 2e-5


def energy_names(md):
    """The energies E_*, the outputs the model description names so, in its order."""
    return [v.name for v in md.modelVariables
            if v.causality == "output" and v.name.startswith("E_")]


def derivative_pairs(md):
    """The (derivative, state) pairs the FMU declares: v of x, a of v, and the power P_k of each
    energy E_k, in the model description's order of the states."""
    return [("v", "x"), ("a", "v")] + [("P_" + e[2:], e) for e in energy_names(md)]

#: A state event located by CVode's root finding: well inside 1e-6 s.
STOP_TOL = 1e-6


def me(fmu_dir, md, **kw):
    kw.setdefault("solver", "CVode")
    kw.setdefault("relative_tolerance", RTOL)
    return simulate_fmu(fmu_dir, model_description=md, fmi_type="ModelExchange",
                        output=["v", "x", "a"] + energy_names(md), **kw)


def assert_follows_the_closed_form(got, fmu_dir, md, **kw):
    """A Model Exchange run `got` against the Co-Simulation's closed form of the same inputs
    (`kw`: stop_time, output_interval, input), at the Co-Simulation's output times: v and x
    within V_REL and X_REL, the energies within E_REL (exactly 0 where the closed form's are);
    and held at every stop (v never below 0). Returns the relative errors by name."""
    ref = simulate_fmu(fmu_dir, model_description=md, fmi_type="CoSimulation",
                       output=["v", "x"] + energy_names(md), **kw)
    # fmpy records an event twice (before and after it): take the row after, at each second.
    last = {round(t, 9): i for i, t in enumerate(got["time"])}
    rows = np.array([last[round(t, 9)] for t in ref["time"]])
    dv = np.abs(got["v"][rows] - ref["v"]).max()
    dx = np.abs(got["x"][rows] - ref["x"]).max()
    assert dv < V_REL * np.abs(ref["v"]).max(), f"max |dv| = {dv} m/s"
    assert dx < X_REL * ref["x"][-1], f"max |dx| = {dx} m"
    errors = {"v": dv / np.abs(ref["v"]).max(), "x": dx / ref["x"][-1]}
    for name in energy_names(md):
        scale = np.abs(ref[name]).max()
        de = np.abs(got[name][rows] - ref[name]).max()
        if scale == 0.0:
            assert de == 0.0, f"{name}: {de} J where the closed form has none"
        else:
            assert de < E_REL * scale, f"{name}: max |dE| = {de} J of {scale} J"
        errors[name] = de / scale if scale else de
    # A real drive: traction, brake, aero and rolling resistance all took their share.
    took = ["E_traction", "E_brake", "E_aero", "E_roll"]
    assert all(ref[n][-1] > 1e5 for n in took), [ref[n][-1] for n in took]
    # Held at every cycle stop: no creeping back, no chattering through v = 0 (before a stop
    # event fmpy records the solver's overshoot, ~1e-11 m/s below 0; after it, v is 0).
    assert got["v"][rows].min() >= 0.0
    return errors


def test_model_description_declares_model_exchange(fmu_path, model_description):
    md = model_description
    assert validate_fmu(fmu_path) == []
    assert md.modelExchange is not None and md.coSimulation is not None
    # One binary for both interfaces.
    assert md.modelExchange.modelIdentifier == md.coSimulation.modelIdentifier
    assert [(d.variable.name, d.variable.derivative.name) for d in md.derivatives] == \
        derivative_pairs(md)
    assert len(energy_names(md)) == 6, energy_names(md)
    assert md.numberOfEventIndicators == 1


@pytest.mark.parametrize("name", list(V.CYCLES))
def test_cycles_follow_the_closed_form(fmu_dir, model_description, name):
    """The demand forces of the cycle as zero-order-hold inputs: CVode on the Model Exchange
    interface lands on the Co-Simulation's closed form at every second, to its tolerance."""
    cycle = V.read_cycle(name)
    inputs = V.open_loop_inputs(V.demand(cycle))
    kw = dict(stop_time=cycle.duration, output_interval=1.0, input=inputs)
    assert_follows_the_closed_form(me(fmu_dir, model_description, **kw), fmu_dir,
                                   model_description, **kw)


def state_events(res, input_times=()):
    """The rows just after each state event: fmpy records a row before and one after every
    event, at the event's time; the input events (`input_times`) and the start are left out."""
    t = res["time"]
    return [i for i in range(1, len(t)) if t[i] == t[i - 1] and t[i] > 0.0
            and not any(abs(t[i] - e) < 1e-9 for e in input_times)]


def test_a_braking_stop_is_located_and_held(fmu_dir, model_description):
    """From 20 m/s with 3000 N of brake: the stop where the closed form puts it, then held at
    v = 0 exactly."""
    body, fb, v0 = V.TABLE1, 3000.0, 20.0
    slope, roll = 0.0, body.Cr * body.m * body.g
    t_stop, x_stop = cf.stop_time_and_distance(-(fb + roll + slope) / body.m, body.k / body.m, v0)
    got = me(fmu_dir, model_description, stop_time=20.0, output_interval=0.5,
             start_values={"v0": v0, "F_brake": fb})
    (i,) = state_events(got)
    t_event = got["time"][i]
    assert abs(t_event - t_stop) < STOP_TOL, (t_event, t_stop)
    after = np.arange(len(got)) >= i
    assert np.all(got["v"][after] == 0.0) and np.all(got["a"][after] == 0.0)
    assert np.abs(got["x"][after] - x_stop).max() < 1e-6 * x_stop
    # Before the stop, on the closed form.
    for t, v, x in zip(got["time"][~after], got["v"][~after], got["x"][~after]):
        xr, vr = cf.advance(body, 0.0, fb, 0.0, 0.0, v0, t)
        assert abs(v - vr) < 1e-6 * v0 and abs(x - xr) < 1e-6 * x_stop, (t, v, vr, x, xr)


def test_a_stop_uphill_rolls_back(fmu_dir, model_description):
    """Coasting up a 8 % slope without brake: the stop, then the roll-back in the same run, on
    the closed form's trajectory."""
    body, theta, v0 = V.TABLE1, 0.08, 10.0
    slope, roll = body.m * body.g * math.sin(theta), body.Cr * body.m * body.g * math.cos(theta)
    t_stop, _ = cf.stop_time_and_distance(-(slope + roll) / body.m, body.k / body.m, v0)
    got = me(fmu_dir, model_description, stop_time=30.0, output_interval=0.5,
             start_values={"v0": v0, "theta": theta})
    (i,) = state_events(got)
    assert abs(got["time"][i] - t_stop) < STOP_TOL, (got["time"][i], t_stop)
    # The event update rolled the car back from rest: v = 0, and the acceleration downhill.
    assert got["v"][i] == 0.0 and got["a"][i] < 0.0 < got["a"][i - 1] + 1.0
    assert got["v"][-1] < -5.0
    for t, v, x in zip(got["time"], got["v"], got["x"]):
        xr, vr = cf.advance(body, 0.0, 0.0, theta, 0.0, v0, t)
        assert abs(v - vr) < 1e-6 * v0 and abs(x - xr) < 1e-6 * max(1.0, abs(xr)), (t, v, vr)


def test_breakaway_when_the_slope_overcomes_the_brake(fmu_dir, model_description):
    """Parked with 500 N of brake while the road tilts (theta a continuous ramp input, 0.01 rad/s):
    held until m g sin(theta) exceeds brake plus rolling resistance (a state event of the held
    mode's indicator), then rolling back.

    fmpy sets a continuous input only when it evaluates the event indicators and at output
    points, not before each derivative: over a long output interval CVode sees the slope jump
    between its evaluations and gives up (mxstep). A 0.01 s output interval keeps the ramp's
    steps small."""
    body, fb, rate = V.TABLE1, 500.0, 0.01
    # m g sin(th) = fb + Cr m g cos(th): sin(th) - Cr cos(th) = fb / (m g).
    q = fb / (body.m * body.g)
    th = math.asin(q / math.hypot(1.0, body.Cr)) + math.atan(body.Cr)
    t_away = th / rate
    ramp = np.array([(0.0, fb, 0.0), (40.0, fb, 40.0 * rate)],
                    dtype=[("time", np.float64), ("F_brake", np.float64), ("theta", np.float64)])
    got = me(fmu_dir, model_description, stop_time=10.0, output_interval=0.01, input=ramp)
    (i,) = state_events(got, input_times=ramp["time"])
    assert abs(got["time"][i] - t_away) < STOP_TOL, (got["time"][i], t_away)
    before = np.arange(len(got)) < i
    assert np.all(got["v"][before] == 0.0) and np.all(got["x"][before] == 0.0)
    assert np.all(got["a"][before] == 0.0) and got["a"][i] < 0.0
    assert got["v"][-1] < 0.0


def test_released_brake_on_a_slope_rolls_back_from_the_input_event(fmu_dir, model_description):
    """Parked on a 10 % slope with 3000 N of brake, released at t = 5 s (an input event): the
    event update lets the car go at 5 s, and it rolls back on the closed form's trajectory."""
    body, theta = V.TABLE1, 0.1
    inputs = V.hold(np.array([0.0, 5.0, 20.0]), F_brake=np.array([3000.0, 0.0]),
                    theta=np.array([theta, theta]))
    got = me(fmu_dir, model_description, stop_time=20.0, output_interval=0.5, input=inputs)
    # No state event: the car goes at the input event, in its event update.
    assert state_events(got, input_times=inputs["time"]) == []
    i = max(k for k in range(len(got)) if got["time"][k] == 5.0)
    held = got["time"] < 5.0
    assert np.all(got["a"][held] == 0.0) and got["a"][i] < 0.0
    held[:i] = True
    assert np.all(got["v"][held] == 0.0) and np.all(got["x"][held] == 0.0)
    for t, v, x in zip(got["time"][~held], got["v"][~held], got["x"][~held]):
        xr, vr = cf.advance(body, 0.0, 0.0, theta, 0.0, 0.0, t - 5.0)
        assert abs(v - vr) < 1e-6 * max(1.0, abs(vr)) and abs(x - xr) < 1e-6 * max(1.0, abs(xr))


def test_euler_holds_the_car_after_a_stop(fmu_dir, model_description):
    """fmpy's fixed-step Euler with its own event handling: within its O(h) error of the closed
    form, and held after the stop (no chattering of the brake through v = 0)."""
    body, fb, v0 = V.TABLE1, 3000.0, 20.0
    # fmpy's Euler steps at the output interval.
    got = me(fmu_dir, model_description, solver="Euler", step_size=1e-3, stop_time=20.0,
             output_interval=1e-3, start_values={"v0": v0, "F_brake": fb})
    t_stop, _ = cf.stop_time_and_distance(-(fb + body.Cr * body.m * body.g) / body.m,
                                           body.k / body.m, v0)
    # fmpy's Euler compares the indicator with its value before the stop event's update (the
    # speed past 0), so it reports one more event a step later, at which nothing changes.
    i = state_events(got)[0]
    assert abs(got["time"][i] - t_stop) < 2e-3
    after = np.arange(len(got)) >= i
    assert np.all(got["v"][after] == 0.0)
    for t, v in zip(got["time"][~after], got["v"][~after]):
        assert abs(v - cf.advance(body, 0.0, fb, 0.0, 0.0, v0, t)[1]) < 1e-2
