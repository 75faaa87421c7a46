"""The three drive cycles through fmpy: open loop, closed loop, and against the Rust loader.

The force demand is computed in Python (`vehicle.demand`) from the cycle alone; the reference
motion is the Python closed form (`closed_form`); neither shares code with the Rust FMU.
"""
import csv
import functools
import subprocess

import numpy as np
import pytest
from fmpy import simulate_fmu

import closed_form as cf
import vehicle as V

CYCLES = list(V.CYCLES)

#: FMU vs the Python closed form for the same held inputs (justified at cf.TOLERANCE).
CLOSED_FORM_TOL = cf.TOLERANCE

#: The same FMU run twice with different step sizes, or by two importers: the closed-form
#: integration is step-size independent up to round-off.
SAME_FMU_TOL = 1e-12

REAL_OUTPUTS = ["v", "x", "a", "F_aero", "F_roll", "F_slope", "F_traction_applied",
                "F_brake_applied", "P_traction"]
OUTPUTS = REAL_OUTPUTS + ["limit_exceeded"]


@functools.lru_cache(maxsize=None)
def _cycle_and_demand(name):
    cycle = V.read_cycle(name)
    return cycle, V.demand(cycle)


@pytest.fixture(scope="module")
def open_loop(fmu_dir, model_description):
    """simulate_fmu with the demand as a zero-order-hold input array; cached per (cycle, step)."""

    @functools.lru_cache(maxsize=None)
    def run(name, step):
        cycle, d = _cycle_and_demand(name)
        return simulate_fmu(fmu_dir, model_description=model_description,
                            stop_time=cycle.duration, output_interval=step,
                            input=V.open_loop_inputs(d), output=OUTPUTS)

    return run


def reference(name):
    """The Python closed form driven by the demand, at the cycle's sample times."""
    cycle, d = _cycle_and_demand(name)
    x, v = [0.0], [0.0]
    for i in range(len(d.force)):
        xi, vi = cf.advance(V.TABLE1, d.traction[i], d.brake[i], 0.0, x[-1], v[-1],
                            cycle.t[i + 1] - cycle.t[i])
        x.append(xi)
        v.append(vi)
    return np.array(x), np.array(v)


def open_loop_bounds(cycle):
    """Bounds of the open-loop speed and distance errors against the linear cycle.

    Derivation (one interval of length h, s = time into it, u = v_i + a s the ramp, beta = k/m):
    the demand holds F = m a + Cr m g + k mean(u^2), so the error e = v - u obeys

        e' = beta (mean(u^2) - u^2) - beta (v + u) e.

    The first term has zero mean: its integral E(s) = beta (v_i a (s - s^2) + a^2 (s - s^3)/3)
    (h = 1) is the within-interval deviation and vanishes again at s = h. The second term damps
    (v + u >= 0 while moving forward); fed with E it leaves, to second order, a drift per
    interval of

        d_i = -2 beta int_0^h u E ds = -(beta^2 / 3) (v_i^2 a + v_i a^2 + 4 a^3 / 15) h^3

    (about -(beta^2/3) v^2 a h^3: the car lags while accelerating, leads while braking). The
    damping only shrinks errors and every stop resets them (an early arrival is held at 0, a late
    one is stopped by rolling resistance when the demand is 0), so |e| at the samples is at most
    B = sum |d_i|; 5 % margin covers the third-order terms (relative size beta v h < 1 %). For
    the distance, int e over an interval is e_i h + int E, with int_0^h E ds =
    beta (v_i a / 6 + a^2 / 12) h^3, so |x - x_cycle| <= T B + sum |int E|.
    """
    beta = V.TABLE1.k / V.TABLE1.m
    v, a, h = cycle.v[:-1], np.diff(cycle.v) / np.diff(cycle.t), np.diff(cycle.t)
    d = beta ** 2 / 3 * np.abs(v * v * a + v * a * a + 4 * a ** 3 / 15) * h ** 3
    speed = 1.05 * float(d.sum())
    dist = cycle.duration * speed + 1.05 * float(np.sum(np.abs(beta * (v * a / 6 + a * a / 12))
                                                          * h ** 3))
    return speed, dist


@pytest.mark.parametrize("name", CYCLES)
def test_open_loop_equals_closed_form(open_loop, name):
    """The FMU's outputs for the demand are the exact solution for those held inputs."""
    cycle, d = _cycle_and_demand(name)
    res = open_loop(name, 1.0)
    np.testing.assert_allclose(res["time"], cycle.t, rtol=0, atol=1e-9)
    x_ref, v_ref = reference(name)
    np.testing.assert_allclose(res["v"], v_ref, rtol=CLOSED_FORM_TOL, atol=CLOSED_FORM_TOL)
    np.testing.assert_allclose(res["x"], x_ref, rtol=CLOSED_FORM_TOL, atol=CLOSED_FORM_TOL)
    b = V.TABLE1
    v = res["v"]
    # The outputs after the step from t[i-1] describe the inputs of that step at the new speed.
    ft = np.concatenate([[d.traction[0]], d.traction])
    fb = np.concatenate([[d.brake[0]], d.brake])
    np.testing.assert_allclose(res["F_aero"], b.k * v * np.abs(v), rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(res["F_slope"], 0.0)
    # fmpy interpolates even a held input (w0 F + w1 F), which may cost an ulp.
    np.testing.assert_allclose(res["F_traction_applied"], ft, rtol=1e-15, atol=0)
    np.testing.assert_allclose(res["F_brake_applied"], fb, rtol=1e-15, atol=0)
    np.testing.assert_allclose(res["P_traction"], ft * v, rtol=1e-12, atol=1e-12)
    moving = np.abs(v_ref) > 1e-6
    np.testing.assert_allclose(res["F_roll"][moving], b.Cr * b.m * b.g, rtol=1e-12)
    # At a stop the two solutions may disagree on the last 1e-13 m/s, which flips a between
    # "still moving" and "held": compare a where the reference is clearly moving or at rest.
    a_ref = np.array([cf.acceleration(b, ft[i], fb[i], 0.0, v_ref[i]) for i in range(len(v))])
    clear = moving | (v_ref == 0.0)
    np.testing.assert_allclose(res["a"][clear], a_ref[clear], rtol=CLOSED_FORM_TOL,
                               atol=CLOSED_FORM_TOL)
    assert not res["limit_exceeded"].any(), "the demand is within the limits on all cycles"


@pytest.mark.parametrize("name", CYCLES)
def test_open_loop_reproduces_the_cycle(open_loop, name):
    """The demand, fed open loop, reproduces the cycle speed within the bound derived in
    `open_loop_bounds` (about 1e-3 m/s: the aero drag along the exact trajectory is not that
    along the linear ramp); the distance within T B plus the within-interval deviation."""
    cycle, _ = _cycle_and_demand(name)
    res = open_loop(name, 1.0)
    speed_tol, dist_tol = open_loop_bounds(cycle)
    err = np.max(np.abs(res["v"] - cycle.v))
    assert err <= speed_tol, f"{name}: max speed error {err:.3e} m/s > bound {speed_tol:.3e}"
    distance = float(np.sum(np.diff(cycle.t) * (cycle.v[:-1] + cycle.v[1:]) / 2))
    dist_err = abs(res["x"][-1] - distance)
    assert dist_err <= dist_tol, f"{name}: distance error {dist_err:.3e} m > {dist_tol:.3e}"


@pytest.mark.parametrize("name", CYCLES)
def test_open_loop_is_step_size_independent(open_loop, name):
    """Ten steps of 0.1 s land where one step of 1 s lands (exact integration)."""
    coarse, fine = open_loop(name, 1.0), open_loop(name, 0.1)
    at_seconds = fine[::10]
    np.testing.assert_allclose(at_seconds["time"], coarse["time"], rtol=0, atol=1e-9)
    for name_ in ["v", "x"]:
        np.testing.assert_allclose(at_seconds[name_], coarse[name_],
                                   rtol=SAME_FMU_TOL, atol=SAME_FMU_TOL, err_msg=name_)


@pytest.fixture(scope="module")
def closed_loop(fmu_dir, model_description):
    @functools.lru_cache(maxsize=None)
    def run(name, step):
        cycle, _ = _cycle_and_demand(name)
        return V.drive(fmu_dir, model_description, cycle, step)

    return run


@pytest.mark.parametrize("name,step", [(c, 0.1) for c in CYCLES] + [("hwfet", 0.01)])
def test_closed_loop_tracks_within_epa_tolerance(closed_loop, name, step):
    """A driver stepping FMU2Slave (feedforward + PI, limited forces) stays inside the EPA band
    (+-2 mph within +-1 s of the schedule) at every communication point, and the forces the
    FMU applies stay inside the measured limits (2500 N, 7460 N, 92.5 kW)."""
    run = closed_loop(name, step)
    bad = V.epa_violations(run.cycle, run.t, run.v)
    assert not bad.any(), f"{name}: {bad.sum()} points outside the EPA band, first at " \
                          f"t = {run.t[bad][0]:.2f} s"
    assert run.F_traction.max() <= V.LIMITS.traction
    assert run.F_brake.max() <= V.LIMITS.brake
    assert run.P_traction.max() <= V.LIMITS.power
    assert not run.limit_exceeded.any()
    assert (run.F_traction >= 0).all() and (run.F_brake >= 0).all()


def _run_fmu_available(binary):
    res = subprocess.run([str(binary), "run-fmu", "--help"], capture_output=True, text=True,
                         timeout=60)
    if res.returncode == 0:
        return True
    if "unrecognized subcommand" in res.stderr:
        return False
    raise AssertionError(f"`vehicle-body run-fmu --help` failed:\n{res.stdout}{res.stderr}")


def _read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = {}
    for key in rows[0]:
        col = [r[key].strip() for r in rows]
        if all(c.lower() in ("true", "false") for c in col):
            out[key] = np.array([c.lower() == "true" for c in col], dtype=float)
        else:
            out[key] = np.array([float(c) for c in col])
    return out


@pytest.mark.parametrize("name", CYCLES)
def test_fmpy_equals_the_rust_loader(open_loop, vehicle_body_bin, fmu_path, tmp_path, name):
    """`vehicle-body run-fmu` and fmpy run the same FMU with the same inputs and steps: every
    output agrees to 1e-12 (relative to 1 + |value|)."""
    if not _run_fmu_available(vehicle_body_bin):
        pytest.skip("`vehicle-body run-fmu` does not exist yet (the Rust loader's CLI lands on "
                    "main later)")
    cycle, d = _cycle_and_demand(name)
    step = 0.1
    inputs = tmp_path / "inputs.csv"
    with open(inputs, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["time", "F_traction", "F_brake", "theta"])
        for i, t in enumerate(cycle.t):
            j = min(i, len(d.force) - 1)
            w.writerow([repr(float(t)), repr(float(d.traction[j])), repr(float(d.brake[j])), "0"])
    out = tmp_path / "out.csv"
    res = subprocess.run([str(vehicle_body_bin), "run-fmu", fmu_path, "--stop",
                          repr(cycle.duration), "--step", repr(step), "--input", str(inputs),
                          "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stdout + res.stderr
    rust = _read_csv(out)
    assert set(OUTPUTS) <= set(rust), f"missing outputs: {set(OUTPUTS) - set(rust)}"
    fmpy_res = open_loop(name, step)
    assert len(rust["time"]) == len(fmpy_res), "one row per communication point"
    np.testing.assert_allclose(rust["time"], fmpy_res["time"], rtol=1e-12, atol=1e-9)
    worst = 0.0
    for key in OUTPUTS:
        a = np.asarray(fmpy_res[key], dtype=float)
        diff = np.abs(a - rust[key]) / (1.0 + np.abs(rust[key]))
        worst = max(worst, float(diff.max()))
        assert diff.max() <= SAME_FMU_TOL, \
            f"{key}: worst difference {diff.max():.3e} at t = {rust['time'][diff.argmax()]}"
    print(f"{name}: fmpy vs run-fmu worst relative difference {worst:.3e}")
