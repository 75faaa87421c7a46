"""FMI mechanics through fmpy: variable communication steps, the FMI call log, the FMU's own log,
FMU state save/restore and (de)serialization."""
import math
import re
from ctypes import byref

import numpy as np
import pytest
from fmpy import instantiate_fmu, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE, printLogMessage
from fmpy.logging import addLoggerProxy

import closed_form as cf
import vehicle as V

TOL = cf.TOLERANCE  # FMU vs closed form: round-off only (justified there)
STATE_VARS = ["v", "x", "a", "F_aero", "F_roll", "F_slope", "F_traction_applied",
              "F_brake_applied", "P_traction"]


def random_inputs(seed, n):
    """n steps of irregular length (1 ms to 2 s) with random forces and slopes, including
    coasting, hard braking, standstill holds and roll-backs."""
    rng = np.random.default_rng(seed)
    h = np.exp(rng.uniform(math.log(1e-3), math.log(2.0), n))
    ft = np.where(rng.random(n) < 0.6, rng.uniform(0, 2500, n), 0.0)
    fb = np.where(rng.random(n) < 0.3, rng.uniform(0, 7460, n), 0.0)
    theta = np.where(rng.random(n) < 0.4, rng.uniform(-0.12, 0.12, n), 0.0)
    return h, ft, fb, theta


def run_slave(fmu_dir, md, h, ft, fb, theta, substeps=1, **start):
    """Step FMU2Slave through the inputs, each step optionally cut into equal substeps."""
    out = []
    with V.Slave(fmu_dir, md, start_values=start) as s:
        t = 0.0
        out.append(s.get("v", "x"))
        for k in range(len(h)):
            s.set(F_traction=ft[k], F_brake=fb[k], theta=theta[k])
            for _ in range(substeps):
                s.step(h[k] / substeps, t)
                t += h[k] / substeps
            out.append(s.get("v", "x"))
    return np.array(out)


@pytest.mark.parametrize("seed", [1, 2])
def test_irregular_steps_with_fmu2slave_follow_the_closed_form(fmu_dir, model_description, seed):
    """300 irregular steps (1 ms to 2 s), random inputs held over each: the FMU lands where the
    closed form does at every communication point."""
    h, ft, fb, theta = random_inputs(seed, 300)
    got = run_slave(fmu_dir, model_description, h, ft, fb, theta, v0=5.0)
    x, v = 0.0, 5.0
    ref = [(v, x)]
    for k in range(len(h)):
        x, v = cf.advance(V.TABLE1, ft[k], fb[k], theta[k], x, v, h[k])
        ref.append((v, x))
    ref = np.array(ref)
    np.testing.assert_allclose(got[:, 0], ref[:, 0], rtol=TOL, atol=TOL, err_msg="v")
    np.testing.assert_allclose(got[:, 1], ref[:, 1], rtol=TOL, atol=TOL, err_msg="x")
    assert (ref[:, 0] < 0).any() and (ref[:, 0] == 0).any() and (ref[:, 0] > 0).any(), \
        "the random run covers forward motion, standstill and rolling back"


def test_cutting_steps_into_substeps_changes_nothing(fmu_dir, model_description):
    """Each held-input step cut into 7 substeps: the same result up to round-off (1e-12)."""
    h, ft, fb, theta = random_inputs(3, 200)
    whole = run_slave(fmu_dir, model_description, h, ft, fb, theta, v0=5.0)
    cut = run_slave(fmu_dir, model_description, h, ft, fb, theta, substeps=7, v0=5.0)
    np.testing.assert_allclose(cut, whole, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("h", [1e-9, 1e-6, 1e-4])
@pytest.mark.parametrize("v0,F_t,F_b,theta", [(20.0, 1500.0, 0.0, 0.0), (20.0, 0.0, 3000.0, 0.0),
                                              (0.0, 2000.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.05)])
def test_tiny_steps_lose_no_accuracy(fmu_dir, model_description, h, v0, F_t, F_b, theta):
    """1000 steps of 1 ns, 1 us or 0.1 ms land where one step of 1000 h does (1e-12): the small-
    step forms of the closed form keep full precision (distances from rest grow like a t^2/2)."""
    with V.Slave(fmu_dir, model_description, start_values={"v0": v0}) as s:
        s.set(F_traction=F_t, F_brake=F_b, theta=theta)
        t = 0.0
        for _ in range(1000):
            s.step(h, t)
            t += h
        v, x = s.get("v", "x")
    x_ref, v_ref = cf.advance(V.TABLE1, F_t, F_b, theta, 0.0, v0, 1000 * h)
    assert v == pytest.approx(v_ref, rel=1e-12, abs=1e-12 * max(1.0, abs(v0)))
    assert x == pytest.approx(x_ref, rel=1e-12)


def test_simulate_fmu_input_events_make_variable_steps(fmu_dir, model_description):
    """Input changes at irregular times: fmpy ends a step at each (the FMU declares
    canHandleVariableCommunicationStepSize) and the result follows the closed form."""
    events = np.array([0.0, 0.37, 1.91, 2.5, 4.003, 5.5, 7.25, 9.0])
    ft = np.array([2500.0, 1800.0, 0.0, 0.0, 1200.0, 0.0, 0.0])
    fb = np.array([0.0, 0.0, 0.0, 6000.0, 0.0, 0.0, 300.0])
    theta = np.array([0.0, 0.02, 0.0, 0.0, -0.03, 0.08, 0.08])
    signal = V.hold(events, F_traction=ft, F_brake=fb, theta=theta)
    calls = []
    res = simulate_fmu(fmu_dir, model_description=model_description, stop_time=9.0,
                       output_interval=1.0, input=signal, output=["v", "x"],
                       start_values={"v0": 3.0}, fmi_call_logger=calls.append)
    steps = [float(m.group(1)) for m in
             (re.search(r"communicationStepSize=([^,]+),", c) for c in calls) if m]
    assert len(set(np.round(steps, 12))) > 3, f"steps should vary, got {steps}"
    t = res["time"]
    for e in events[1:-1]:
        assert np.isclose(t, e, rtol=0, atol=1e-12).any(), f"no communication point at {e}"

    def held_inputs(t0):
        i = int(np.searchsorted(events, t0 + 1e-12, side="right")) - 1
        return ft[i], fb[i], theta[i]

    xs, vs = cf.simulate(V.TABLE1, held_inputs, list(t), v0=3.0)
    np.testing.assert_allclose(res["v"], vs, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(res["x"], xs, rtol=TOL, atol=TOL)


CALL_RE = re.compile(r"^(fmi2\w+)\((.*)\)(?: -> (\S+))?$")
# The call sequence of fmpy.simulation.simulateCS for an FMI 2.0 co-simulation FMU: instantiate,
# setup, start values, initialization (inputs applied inside it), the first sample, then per
# communication step: inputs, doStep, outputs; finally terminate and free.
SEQUENCE_RE = re.compile(
    r"^fmi2Instantiate fmi2SetupExperiment (fmi2Set(Real|Boolean) )*fmi2EnterInitializationMode "
    r"(fmi2Set(Real|Boolean) )*fmi2ExitInitializationMode (fmi2Get(Real|Boolean) )+"
    r"((fmi2Set(Real|Boolean) )*fmi2DoStep (fmi2Get(Real|Boolean) )+)+"
    r"fmi2Terminate fmi2FreeInstance$")


def test_fmi_call_log_is_the_documented_sequence_and_all_ok(fmu_dir, model_description):
    """The FMI call log of simulate_fmu: the sequence fmpy documents for co-simulation, every
    status OK, communication points contiguous from 0 to the stop time."""
    cycle = V.read_cycle("hwfet")
    d = V.demand(cycle)
    calls = []
    simulate_fmu(fmu_dir, model_description=model_description, stop_time=60.0,
                 output_interval=0.5, input=V.open_loop_inputs(d),
                 start_values={"Cr": 0.012, "clip_to_limits": True},
                 output=["v", "x", "limit_exceeded"], fmi_call_logger=calls.append)
    parsed = [CALL_RE.match(c) for c in calls]
    assert all(parsed), [c for c, p in zip(calls, parsed) if not p]
    names = [p.group(1) for p in parsed]
    assert SEQUENCE_RE.match(" ".join(names)), names[:12]
    for p, c in zip(parsed, calls):
        if p.group(1) == "fmi2Instantiate":
            assert p.group(3) not in (None, "0x0"), c
        elif p.group(1) == "fmi2FreeInstance":
            assert p.group(3) is None, c
        else:
            assert p.group(3) == "OK", c
    points = [(float(re.search(r"currentCommunicationPoint=([^,]+)", c).group(1)),
               float(re.search(r"communicationStepSize=([^,]+)", c).group(1)))
              for c in calls if c.startswith("fmi2DoStep")]
    assert len(points) == 120
    assert points[0][0] == 0.0
    for (t0, h0), (t1, _) in zip(points, points[1:]):
        assert t1 == pytest.approx(t0 + h0, abs=1e-12)
    assert points[-1][0] + points[-1][1] == pytest.approx(60.0, abs=1e-12)
    clip = next(v.valueReference for v in model_description.modelVariables
                if v.name == "clip_to_limits")
    assert any(f"vr=[{clip}]" in c and c.startswith("fmi2SetBoolean") for c in calls), \
        "clip_to_limits was set through fmi2SetBoolean"


# fmpy's native logger proxy (fmpy/logging) keeps ONE process-wide pointer to the last Python
# logger passed to simulate_fmu(logger=...), and every later instance's messages go through it,
# also those of instances created with fmpy's default callbacks. Once simulate_fmu returns, the
# ctypes wrapper of our logger is garbage and the next FMU message (say an fmi2Error) jumps into
# freed memory: a segfault that looks like the FMU's. So point the proxy back at fmpy's own
# printer, kept alive here for the life of the process.
_PRINT_LOGGER = fmi2CallbackLoggerTYPE(printLogMessage)


def _restore_fmpy_default_logger():
    callbacks = fmi2CallbackFunctions()
    callbacks.logger = _PRINT_LOGGER
    addLoggerProxy(byref(callbacks))


def test_fmu_log_messages_use_declared_categories(fmu_dir, model_description):
    """With logging on, the FMU logs every call (logCalls) and the stop inside a step
    (logEvents), always with a category from the model description and status OK."""
    declared = {c.name for c in model_description.logCategories}
    messages = []

    def logger(component, instance, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    try:
        simulate_fmu(fmu_dir, model_description=model_description, stop_time=3.0,
                     output_interval=1.0, start_values={"v0": 5.0, "F_brake": 7000.0},
                     debug_logging=True, logger=logger, output=["v"])
    finally:
        _restore_fmpy_default_logger()
    assert messages
    assert {c for _, c, _ in messages} <= declared, messages
    assert all(s == 0 for s, _, _ in messages), messages
    assert any(c == "logCalls" and "fmi2DoStep" in m for _, c, m in messages)
    assert any(c == "logEvents" for _, c, _ in messages), "the stop is an event"


# --- FMU state ----------------------------------------------------------------------------------

def _continue(slave, t0, h, n, ft, fb, theta):
    """n steps of h from t0 with the inputs of step k; returns every output, bit for bit."""
    rows = []
    t = t0
    for k in range(n):
        slave.set(F_traction=ft[k], F_brake=fb[k], theta=theta[k])
        slave.step(h, t)
        t = t0 + (k + 1) * h
        rows.append(tuple(slave.get(*STATE_VARS)) + tuple(slave.get_bool("limit_exceeded")))
    return rows


def test_get_and_set_fmu_state_replays_bit_exactly(fmu_dir, model_description):
    """getFMUState at t = 20 s, run on, setFMUState, run the same again: identical outputs; the
    state restores also the inputs and parameters set before it was taken."""
    _, ft, fb, theta = random_inputs(4, 80)
    with V.Slave(fmu_dir, model_description, start_values={"m": 1600.0, "v0": 8.0}) as s:
        _continue(s, 0.0, 0.25, 80, ft, fb, theta)
        state = s.fmu.getFMUState()
        before = s.get(*STATE_VARS)
        first = _continue(s, 20.0, 0.25, 80, ft[::-1], fb[::-1], theta[::-1])
        s.fmu.setFMUState(state)
        assert s.get(*STATE_VARS) == before
        second = _continue(s, 20.0, 0.25, 80, ft[::-1], fb[::-1], theta[::-1])
        s.fmu.freeFMUState(state)
    assert first == second


def test_serialized_state_restores_in_a_fresh_instance_bit_exactly(fmu_dir, model_description):
    """serializeFMUState -> bytes -> deserializeFMUState in another instance: the run continues
    identically; the bytes round-trip; a corrupted copy is refused and changes nothing."""
    _, ft, fb, theta = random_inputs(5, 80)
    with V.Slave(fmu_dir, model_description, start_values={"C_d": 0.35, "v0": 8.0},
                 instance_name="a") as a:
        _continue(a, 0.0, 0.25, 80, ft, fb, theta)
        state = a.fmu.getFMUState()
        blob = a.fmu.serializeFMUState(state)
        a.fmu.freeFMUState(state)
        expected = _continue(a, 20.0, 0.25, 80, ft[::-1], fb[::-1], theta[::-1])
    assert isinstance(blob, bytes) and len(blob) > 0
    with V.Slave(fmu_dir, model_description, instance_name="b") as b:
        restored = b.fmu.deserializeFMUState(blob)
        assert b.fmu.serializeFMUState(restored) == blob
        corrupted = bytearray(blob)
        corrupted[len(blob) // 2] ^= 0xFF
        untouched = b.get(*STATE_VARS)
        with pytest.raises(FMICallException):
            b.fmu.deserializeFMUState(bytes(corrupted))
        with pytest.raises(FMICallException):
            b.fmu.deserializeFMUState(blob[:-1])
        assert b.get(*STATE_VARS) == untouched
        b.fmu.setFMUState(restored)
        b.fmu.freeFMUState(restored)
        got = _continue(b, 20.0, 0.25, 80, ft[::-1], fb[::-1], theta[::-1])
    assert got == expected


def test_simulate_fmu_resumes_from_a_serialized_state(fmu_dir, model_description):
    """A simulate_fmu run to t = 10 s left open (terminate=False), its state serialized, and
    simulate_fmu(fmu_state=bytes, start_time=10) in a new instance: the continuation is the
    uninterrupted run, bit for bit (all communication points are binary fractions)."""
    cycle = V.read_cycle("udds")
    signal = V.open_loop_inputs(V.demand(cycle))
    whole = simulate_fmu(fmu_dir, model_description=model_description, stop_time=40.0,
                         output_interval=0.25, input=signal, output=STATE_VARS)
    first = instantiate_fmu(fmu_dir, model_description)
    simulate_fmu(fmu_dir, model_description=model_description, stop_time=10.0,
                 output_interval=0.25, input=signal, output=STATE_VARS, fmu_instance=first,
                 terminate=False, set_stop_time=False)
    state = first.getFMUState()
    blob = first.serializeFMUState(state)
    first.freeFMUState(state)
    first.terminate()
    first.freeInstance()
    resumed = simulate_fmu(fmu_dir, model_description=model_description, start_time=10.0,
                           stop_time=40.0, output_interval=0.25, input=signal,
                           output=STATE_VARS, fmu_state=blob)
    tail = whole[whole["time"] >= 10.0]
    assert len(tail) == len(resumed)
    for name in ["time"] + STATE_VARS:
        np.testing.assert_array_equal(resumed[name], tail[name], err_msg=name)


# --- bad calls, feedthrough, reset, independent instances ----------------------------------------

@pytest.mark.parametrize("call", [
    dict(F_traction=float("nan")), dict(F_traction=float("inf")), dict(F_brake=float("-inf")),
    dict(v=3.0), dict(m=100.0),
    (-1.0, None), (0.0, None), (float("nan"), None), (1.0, 2.0), (1000.0, None),
])
def test_bad_calls_are_refused_and_change_nothing(fmu_dir, model_description, call):
    """NaN/inf, setting an output or a fixed parameter after
    initialization, bad step sizes, a step not starting at the current time or past the stop
    time: fmi2Error (fmpy raises), the state unchanged, and the instance goes on."""
    with V.Slave(fmu_dir, model_description, start_values={"v0": 10.0},
                 stop_time=100.0) as s:
        s.set(F_traction=1000.0)
        s.step(1.0)
        before = s.get(*STATE_VARS)
        with pytest.raises(FMICallException):
            if isinstance(call, dict):
                s.set(**call)
            else:
                h, t = call
                s.fmu.doStep(currentCommunicationPoint=s.time if t is None else t,
                             communicationStepSize=h)
        assert s.get(*STATE_VARS) == before
        s.step(1.0)
        x, v = cf.advance(V.TABLE1, 1000.0, 0.0, 0.0, 0.0, 10.0, 2.0)
        assert s.get("v", "x") == pytest.approx([v, x], rel=TOL)


def test_an_input_outside_its_range_is_clipped_with_one_warning_and_the_run_goes_on(
        fmu_dir, model_description):
    """A PI controller's rounding (F_brake = -5 N) and a slope beyond +-pi/2 through fmpy's
    FMU2Slave: fmi2Warning (fmpy does not raise), the value clipped to the range, one
    logStatusWarning message per variable per run naming the variable, the value and the range,
    and the simulation goes on. F_traction is signed: -5 N is taken as it is, with fmi2OK."""
    from ctypes import c_double, c_uint
    from fmpy.fmi2 import FMU2Slave, fmi2OK, fmi2Warning

    messages = []

    def logger(component, instance, status, category, message):
        messages.append((status, category.decode(), message.decode()))

    callbacks = fmi2CallbackFunctions()
    callbacks.logger = fmi2CallbackLoggerTYPE(logger)
    md = model_description
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=str(fmu_dir),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="clip")
    fmu.instantiate(callbacks=callbacks)

    def set_real(name, x):
        return fmu.fmi2SetReal(fmu.component, (c_uint * 1)(vr[name]), 1, (c_double * 1)(x))

    try:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["v0"]], [10.0])
        fmu.exitInitializationMode()
        t, h = 0.0, 0.5
        for k in range(4):
            assert set_real("F_brake", -5.0) == (fmi2Warning if k == 0 else fmi2OK)
            assert set_real("F_traction", -5.0) == fmi2OK
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t += h
        assert fmu.getReal([vr["F_brake"], vr["F_brake_applied"], vr["F_traction_applied"]]) \
            == [0.0, 0.0, -5.0]
        warnings = [m for m in messages if m[0] == fmi2Warning]
        assert len(warnings) == 1, messages
        status, category, text = warnings[0]
        assert category == "logStatusWarning"
        assert "F_brake" in text and "-5" in text and "[0, inf]" in text, text
        # The run went on with the clipped value: the closed form with F_traction = -5, no brake.
        x, v = cf.advance(V.TABLE1, -5.0, 0.0, 0.0, 0.0, 10.0, t)
        assert fmu.getReal([vr["v"], vr["x"]]) == pytest.approx([v, x], rel=TOL)
        # theta is another variable: its first clip warns too; after fmi2Reset F_brake warns again.
        assert set_real("theta", 2.0) == fmi2Warning
        assert fmu.getReal([vr["theta"]]) == [math.pi / 2]
        fmu.reset()
        assert set_real("F_brake", -1e-9) == fmi2Warning
        assert len([m for m in messages if m[0] == fmi2Warning]) == 3, messages
    finally:
        fmu.freeInstance()


def test_outputs_follow_inputs_set_between_steps(fmu_dir, model_description):
    """a, F_slope, F_traction_applied and P_traction depend directly on the inputs (the
    ModelStructure says so): fmi2GetReal after fmi2SetReal shows the new inputs at once."""
    b = V.TABLE1
    with V.Slave(fmu_dir, model_description, start_values={"v0": 10.0}) as s:
        s.set(F_traction=1000.0, theta=0.1)
        a, slope, ft, p = s.get("a", "F_slope", "F_traction_applied", "P_traction")
        assert a == pytest.approx(cf.acceleration(b, 1000.0, 0.0, 0.1, 10.0), rel=TOL)
        assert slope == pytest.approx(b.m * b.g * math.sin(0.1), rel=TOL)
        assert (ft, p) == (1000.0, 10000.0)


def test_reset_restarts_from_the_start_values(fmu_dir, model_description):
    with V.Slave(fmu_dir, model_description, start_values={"v0": 10.0}) as s:
        s.set(F_traction=2000.0)
        s.step(5.0)
        s.fmu.reset()
        s.set(v0=10.0)
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
        assert s.get("v", "x", "F_traction_applied") == [10.0, 0.0, 0.0]


def test_instances_are_independent_also_on_threads(fmu_dir, model_description):
    """Two instances with different parameters, interleaved in one thread and run on two
    threads at once, give what each gives alone: no shared mutable state."""
    from concurrent.futures import ThreadPoolExecutor

    _, ft, fb, theta = random_inputs(6, 400)
    h = np.full(400, 0.05)
    params = [dict(m=1200.0, v0=3.0), dict(C_d=0.5, v0=7.0)]
    alone = [run_slave(fmu_dir, model_description, h, ft, fb, theta, **p) for p in params]
    with ThreadPoolExecutor(2) as pool:
        threaded = list(pool.map(
            lambda p: run_slave(fmu_dir, model_description, h, ft, fb, theta, **p), params))
    for a, t in zip(alone, threaded):
        np.testing.assert_array_equal(a, t)
    with V.Slave(fmu_dir, model_description, start_values=params[0], instance_name="p") as p, \
            V.Slave(fmu_dir, model_description, start_values=params[1], instance_name="q") as q:
        rows = [[p.get("v", "x")], [q.get("v", "x")]]
        for k in range(400):
            for s, out in zip((p, q), rows):
                s.set(F_traction=ft[k], F_brake=fb[k], theta=theta[k])
                s.step(h[k])
                out.append(s.get("v", "x"))
    for a, r in zip(alone, rows):
        np.testing.assert_array_equal(a, np.array(r))


# --- directional derivatives ----------------------------------------------------------------------

JAC_OUTPUTS = ["v", "x", "a", "F_aero", "F_roll", "F_slope", "F_traction_applied",
               "F_brake_applied", "P_traction"]
JAC_INPUTS = ["F_traction", "F_brake", "theta"]


def expected_jacobian(v, F_t, F_b, theta, s):
    """d(output)/d(input) while moving in direction s (or starting off in it), from Eq. 1 to 4:
    a = (F_t - s F_b - m g sin(theta) - s Cr m g cos(theta) - k v|v|) / m, P = F_t v; v and x
    are states and do not depend on the inputs at the same instant."""
    b = V.TABLE1
    mg = b.m * b.g
    rows = {name: [0.0, 0.0, 0.0] for name in JAC_OUTPUTS}
    rows["a"] = [1.0 / b.m, -s / b.m, (-mg * math.cos(theta) + s * b.Cr * mg * math.sin(theta))
                 / b.m]
    rows["F_slope"] = [0.0, 0.0, mg * math.cos(theta)]
    rows["F_roll"] = [0.0, 0.0, -s * b.Cr * mg * math.sin(theta)]
    rows["F_traction_applied"] = [1.0, 0.0, 0.0]
    rows["F_brake_applied"] = [0.0, 1.0, 0.0]
    rows["P_traction"] = [v, 0.0, 0.0]
    return np.array([rows[n] for n in JAC_OUTPUTS])


@pytest.mark.parametrize("v0,F_t,F_b,theta,s", [
    (15.0, 1000.0, 200.0, 0.03, 1.0),   # driving uphill, a little brake
    (-3.0, 50.0, 100.0, 0.05, -1.0),    # rolling back, braking gently
    (0.0, 2000.0, 300.0, 0.02, 1.0),    # at rest, about to move off
])
def test_directional_derivatives_are_the_exact_jacobian(fmu_dir, model_description,
                                                         v0, F_t, F_b, theta, s):
    """fmi2GetDirectionalDerivative of the outputs with respect to the inputs: the analytic
    Jacobian of Eq. 1 to 4 (1e-12), and central finite differences through fmi2SetReal /
    fmi2GetReal (1e-6: O(delta^2) in theta)."""
    vr = {v.name: v.valueReference for v in model_description.modelVariables}
    unknown = [vr[n] for n in JAC_OUTPUTS]
    with V.Slave(fmu_dir, model_description, start_values={"v0": v0}) as sl:
        sl.set(F_traction=F_t, F_brake=F_b, theta=theta)
        jac = np.array([sl.fmu.getDirectionalDerivative(unknown, [vr[name]], [1.0])
                        for name in JAC_INPUTS]).T
        fd = np.zeros_like(jac)
        base = dict(F_traction=F_t, F_brake=F_b, theta=theta)
        for j, (name, delta) in enumerate(zip(JAC_INPUTS, [1e-2, 1e-2, 1e-6])):
            sl.set(**{**base, name: base[name] + delta})
            up = np.array(sl.get(*JAC_OUTPUTS))
            sl.set(**{**base, name: base[name] - delta})
            down = np.array(sl.get(*JAC_OUTPUTS))
            fd[:, j] = (up - down) / (2 * delta)
        sl.set(**base)
        both = sl.fmu.getDirectionalDerivative(unknown, [vr["F_traction"], vr["theta"]],
                                               [2.0, -0.5])
    np.testing.assert_allclose(jac, expected_jacobian(v0, F_t, F_b, theta, s),
                               rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(jac, fd, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(both, 2.0 * jac[:, 0] - 0.5 * jac[:, 2], rtol=1e-12, atol=1e-12)
