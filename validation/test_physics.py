"""Start values set through fmpy change the result as the physics says.

Each expectation is a closed-form solution of m dv/dt = F - Cr m g - k v|v| (k = 1/2 rho_a C_d A_f)
written out here for its case, directly in the textbook form (tan / tanh / coth with atan / atanh),
not through `closed_form.advance` (which uses the addition-theorem form): the two are checked
against each other at the end of this file.

Coast-down (no force, v > 0): with alpha = Cr g and beta = k/m, dv/dt = -(alpha + beta v^2), so
    atan(v / c) = atan(v0 / c) - omega t,   c = sqrt(alpha / beta),  omega = sqrt(alpha beta):
    v(t) = c tan(phi0 - omega t),  phi0 = atan(v0 / c),
    t_stop = atan(v0 / c) / omega,
    x(t) = ln(cos(phi0 - omega t) / cos(phi0)) / beta,   x_stop = ln(1 + v0^2 / c^2) / (2 beta).
Brakes add F_b / m to alpha; an uphill slope adds g sin(theta) and scales Cr by cos(theta).

Constant traction F > Cr m g: dv/dt = alpha - beta v^2 with alpha = (F - Cr m g)/m, so the speed
tends to the terminal speed v_T = sqrt(alpha / beta) = sqrt((F - Cr m g) / k):
    v(t) = v_T tanh(omega t + atanh(v0 / v_T))   for v0 < v_T,
    v(t) = v_T coth(omega t + acoth(v0 / v_T))   for v0 > v_T,   omega = sqrt(alpha beta).

Rolling back (slope steeper than friction, no brake): w = -v obeys dw/dt = alpha' - beta w^2 with
alpha' = g sin(theta) - Cr g cos(theta), the tanh branch from w = 0.
"""
import math

import numpy as np
import pytest
from fmpy import simulate_fmu

import closed_form as cf
import vehicle as V

TOL = cf.TOLERANCE  # FMU vs closed form: round-off only (justified there)


def body_with(**params) -> cf.Body:
    fields = {n: params.pop(n) for n in ["m", "g", "Cr", "rho_a", "A_f", "C_d"] if n in params}
    return cf.Body(**fields)


def simulate(fmu_dir, md, stop, step, **start_values):
    return simulate_fmu(fmu_dir, model_description=md, stop_time=stop, output_interval=step,
                        start_values=start_values,
                        output=["v", "x", "a", "F_roll", "F_slope", "F_aero",
                                "F_traction_applied", "F_brake_applied", "limit_exceeded"])


def decelerating(v0, alpha, beta, t):
    """dv/dt = -(alpha + beta v^2) from v0 > 0, then at rest: (v, x, t_stop, x_stop)."""
    c, omega = math.sqrt(alpha / beta), math.sqrt(alpha * beta)
    phi0 = math.atan(v0 / c)
    t_stop = phi0 / omega
    x_stop = math.log(1.0 + (v0 / c) ** 2) / (2.0 * beta)
    ts = np.minimum(np.asarray(t, dtype=float), t_stop)
    v = c * np.tan(phi0 - omega * ts)
    x = np.log(np.cos(phi0 - omega * ts) / math.cos(phi0)) / beta
    return np.where(ts >= t_stop, 0.0, v), np.where(ts >= t_stop, x_stop, x), t_stop, x_stop


def accelerating(v0, alpha, beta, t):
    """dv/dt = alpha - beta v^2 (alpha > 0) from v0 >= 0: the speed and the terminal speed."""
    vt, omega = math.sqrt(alpha / beta), math.sqrt(alpha * beta)
    t = np.asarray(t, dtype=float)
    if v0 < vt:
        return vt * np.tanh(omega * t + math.atanh(v0 / vt)), vt
    return vt / np.tanh(omega * t + math.atanh(vt / v0)), vt


COAST_CASES = {
    "table1": dict(v0=30.0),
    "Cr": dict(v0=30.0, Cr=0.02),
    "m": dict(v0=30.0, m=2000.0),
    "C_d": dict(v0=30.0, C_d=0.4),
    "A_f": dict(v0=30.0, A_f=2.8),
    "v0": dict(v0=12.5, x0=100.0),
}


@pytest.mark.parametrize("case", COAST_CASES)
def test_coast_down_time_and_distance(fmu_dir, model_description, case):
    """Coasting from v0: speed on the tan branch, stop at t_stop = atan(v0/c)/omega after
    x_stop, then at rest; each start value moves the result as the formula says."""
    start = dict(COAST_CASES[case])
    b = body_with(**start)
    v0, x0 = start["v0"], start.get("x0", 0.0)
    alpha, beta = b.Cr * b.g, b.k / b.m
    _, _, t_stop, x_stop = decelerating(v0, alpha, beta, 0.0)
    step = 0.7  # not a divisor of t_stop: the stop falls inside a step
    res = simulate(fmu_dir, model_description, math.ceil(t_stop / step + 3) * step, step, **start)
    v_ref, x_ref, _, _ = decelerating(v0, alpha, beta, res["time"])
    np.testing.assert_allclose(res["v"], v_ref, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(res["x"], x0 + x_ref, rtol=TOL, atol=TOL)
    moving = res["v"] > 0
    assert res["time"][moving].max() < t_stop <= res["time"][~moving].min()
    assert (res["v"] >= 0).all(), "coasting never reverses"
    assert res["x"][-1] - x0 == pytest.approx(x_stop, rel=TOL)
    np.testing.assert_array_equal(res["a"][~moving], 0.0)
    if case != "table1":  # the start value changed the answer (Table 1: 30 m/s)
        _, _, t_default, _ = decelerating(30.0, V.TABLE1.Cr * V.TABLE1.g,
                                          V.TABLE1.k / V.TABLE1.m, 0.0)
        assert abs(t_stop - t_default) > 1.0


TERMINAL_CASES = {
    "from rest": dict(F=2000.0, v0=0.0),
    "from above (coth)": dict(F=2000.0, v0=90.0),
    "m": dict(F=2000.0, v0=0.0, m=1800.0),
    "Cr": dict(F=1500.0, v0=10.0, Cr=0.03),
    "C_d": dict(F=2000.0, v0=0.0, C_d=0.25),
    "A_f": dict(F=1000.0, v0=50.0, A_f=2.0),
}


@pytest.mark.parametrize("case", TERMINAL_CASES)
def test_constant_force_tends_to_the_terminal_speed(fmu_dir, model_description, case):
    """Under a constant traction force the speed follows tanh (coth from above) to
    v_T = sqrt((F - Cr m g) / k)."""
    start = dict(TERMINAL_CASES[case])
    F = start.pop("F")
    b = body_with(**start)
    alpha, beta = (F - b.Cr * b.m * b.g) / b.m, b.k / b.m
    res = simulate(fmu_dir, model_description, 600.0, 5.0, F_traction=F, **start)
    v_ref, vt = accelerating(start["v0"], alpha, beta, res["time"])
    assert vt == pytest.approx(math.sqrt((F - b.Cr * b.m * b.g) / b.k), rel=1e-15)
    np.testing.assert_allclose(res["v"], v_ref, rtol=TOL, atol=TOL)
    # 1 - tanh(z) and coth(z) - 1 are both below 2 exp(-2 z) (1.0001 x for z > 5), z >= omega T:
    # after 600 s the car is at the terminal speed to better than 1e-5.
    gap = 2.0001 * vt * math.exp(-2.0 * math.sqrt(alpha * beta) * 600.0)
    assert gap < 1e-5 * vt
    assert abs(res["v"][-1] - vt) <= gap
    np.testing.assert_allclose(res["F_aero"], b.k * res["v"] ** 2, rtol=1e-12)
    # Forward motion: m a = F_t - F_b - F_slope - F_roll - F_aero (Eq. 1).
    m_a = (res["F_traction_applied"] - res["F_brake_applied"] - res["F_slope"]
           - res["F_roll"] - res["F_aero"])
    np.testing.assert_allclose(b.m * res["a"], m_a, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(res["F_roll"], b.Cr * b.m * b.g, rtol=1e-12)


@pytest.mark.parametrize("step", [0.1, 0.3, 10.0])
def test_braking_stops_exactly_and_stays(fmu_dir, model_description, step):
    """Brakes on from 25 m/s: the tan branch with alpha = (F_b + Cr m g)/m, an exact stop inside
    a step, then v = 0 exactly, x constant, a = 0: braking never reverses the car."""
    b, Fb, v0 = V.TABLE1, 5000.0, 25.0
    alpha, beta = (Fb + b.Cr * b.m * b.g) / b.m, b.k / b.m
    res = simulate(fmu_dir, model_description, 30.0, step, v0=v0, F_brake=Fb)
    v_ref, x_ref, t_stop, x_stop = decelerating(v0, alpha, beta, res["time"])
    np.testing.assert_allclose(res["v"], v_ref, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(res["x"], x_ref, rtol=TOL, atol=TOL)
    after = res["time"] >= t_stop
    assert after.sum() >= 2
    np.testing.assert_array_equal(res["v"][after], 0.0)
    np.testing.assert_array_equal(res["a"][after], 0.0)
    assert np.all(res["x"][after] == res["x"][after][0]), "x must not move after the stop"
    assert res["x"][-1] == pytest.approx(x_stop, rel=TOL)
    assert (res["v"] >= 0).all()


@pytest.mark.parametrize("F_t,F_b,theta", [
    (1000.0, 1000.0, 0.0),    # traction within brake + rolling resistance
    (1194.0, 1000.0, 0.0),    # 1194 < 1000 + Cr m g = 1194.35
    (0.0, 600.0, 0.05),       # uphill: m g sin = 747 < 600 + Cr m g cos = 794
    (0.0, 600.0, -0.05),      # downhill, same magnitudes
    (0.0, 0.0, 0.01),         # m g sin = 149.5 < Cr m g cos = 194.3: the tyres hold it
])
def test_static_friction_holds_the_car(fmu_dir, model_description, F_t, F_b, theta):
    """At rest the car stays while |F_t - m g sin(theta)| <= F_b + Cr m g cos(theta)."""
    b = V.TABLE1
    assert cf.held(b, F_t, F_b, theta)
    res = simulate(fmu_dir, model_description, 5.0, 0.5, F_traction=F_t, F_brake=F_b,
                   theta=theta)
    np.testing.assert_array_equal(res["v"], 0.0)
    np.testing.assert_array_equal(res["x"], 0.0)
    np.testing.assert_array_equal(res["a"], 0.0)
    np.testing.assert_allclose(res["F_slope"], b.m * b.g * math.sin(theta), rtol=1e-15)


def test_just_beyond_static_friction_the_car_moves_off(fmu_dir, model_description):
    b = V.TABLE1
    F = 1000.0 + b.Cr * b.m * b.g + 1.0  # 1 N more than brake + rolling resistance
    res = simulate(fmu_dir, model_description, 5.0, 0.5, F_traction=F, F_brake=1000.0)
    # dv/dt = 1 N / m at first: v(0.5 s) ~ 0.5 / 1524
    assert res["v"][1] == pytest.approx(0.5 / b.m, rel=1e-6)
    assert (np.diff(res["v"]) > 0).all()


@pytest.mark.parametrize("step", [0.5, 20.0])
def test_rolling_back_on_a_slope(fmu_dir, model_description, step):
    """No brake on a 0.05 rad hill: the car rolls back from rest on the tanh branch."""
    b, theta = V.TABLE1, 0.05
    alpha = b.g * math.sin(theta) - b.Cr * b.g * math.cos(theta)
    beta = b.k / b.m
    res = simulate(fmu_dir, model_description, 60.0, step, theta=theta)
    w_ref, _ = accelerating(0.0, alpha, beta, res["time"])
    omega = math.sqrt(alpha * beta)
    x_ref = -np.log(np.cosh(omega * res["time"])) / beta
    np.testing.assert_allclose(res["v"], -w_ref, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(res["x"], x_ref, rtol=TOL, atol=TOL)
    assert (res["v"][1:] < 0).all()
    np.testing.assert_allclose(np.abs(res["F_roll"][1:]), b.Cr * b.m * b.g * math.cos(theta),
                               rtol=1e-12)
    np.testing.assert_allclose(res["F_aero"], -b.k * res["v"] ** 2, rtol=1e-12)


@pytest.mark.parametrize("step", [0.25, 30.0])
def test_uphill_stop_then_roll_back_in_the_same_step(fmu_dir, model_description, step):
    """From 10 m/s up a 0.05 rad hill with no force: slows on the tan branch (slope + friction),
    stops at t_s, then rolls back on the tanh branch (slope - friction), also when one step
    contains both."""
    b, theta, v0 = V.TABLE1, 0.05, 10.0
    beta = b.k / b.m
    up = b.g * math.sin(theta) + b.Cr * b.g * math.cos(theta)
    down = b.g * math.sin(theta) - b.Cr * b.g * math.cos(theta)
    res = simulate(fmu_dir, model_description, 30.0, step, v0=v0, theta=theta)
    t = res["time"]
    v_up, x_up, t_s, x_s = decelerating(v0, up, beta, t)
    w_back, _ = accelerating(0.0, down, beta, np.maximum(t - t_s, 0.0))
    x_back = np.log(np.cosh(math.sqrt(down * beta) * np.maximum(t - t_s, 0.0))) / beta
    v_ref = np.where(t < t_s, v_up, -w_back)
    x_ref = np.where(t < t_s, x_up, x_s - x_back)
    np.testing.assert_allclose(res["v"], v_ref, rtol=TOL, atol=TOL)
    np.testing.assert_allclose(res["x"], x_ref, rtol=TOL, atol=TOL)
    assert res["v"][-1] < 0


def test_clip_to_limits_applies_the_measured_limits(fmu_dir, model_description):
    """clip_to_limits: 3000 N asked, 2500 N applied (flagged); above 37 m/s the power limit
    92.5 kW / v takes over. Without it the asked force acts but is flagged."""
    b = V.TABLE1
    res = simulate(fmu_dir, model_description, 1.0, 1.0, F_traction=3000.0,
                   clip_to_limits=True)
    assert res["F_traction_applied"][0] == 2500.0
    assert res["limit_exceeded"].all()
    alpha, beta = (2500.0 - b.Cr * b.m * b.g) / b.m, b.k / b.m
    assert res["v"][-1] == pytest.approx(accelerating(0.0, alpha, beta, 1.0)[0], rel=TOL)
    res = simulate(fmu_dir, model_description, 1.0, 1.0, F_traction=3000.0)
    assert res["F_traction_applied"][0] == 3000.0
    assert res["limit_exceeded"].all()
    res = simulate(fmu_dir, model_description, 0.5, 0.5, F_traction=2500.0, v0=40.0,
                   clip_to_limits=True)
    assert res["F_traction_applied"][0] == pytest.approx(92500.0 / 40.0, rel=1e-15)
    res = simulate(fmu_dir, model_description, 0.5, 0.5, F_brake=8000.0, v0=10.0,
                   clip_to_limits=True)
    assert res["F_brake_applied"][0] == 7460.0


# --- the Python reference against the textbook formulas (no FMU) --------------------------------

@pytest.mark.parametrize("v0,F,Fb,theta,h", [
    (30.0, 0.0, 0.0, 0.0, 7.0), (30.0, 0.0, 0.0, 0.0, 500.0), (0.0, 2000.0, 0.0, 0.0, 33.0),
    (90.0, 2000.0, 0.0, 0.0, 12.0), (25.0, 0.0, 5000.0, 0.0, 3.0), (25.0, 0.0, 5000.0, 0.0, 9.0),
    (0.0, 0.0, 0.0, 0.05, 40.0),
])
def test_reference_agrees_with_the_textbook_formulas(v0, F, Fb, theta, h):
    b = V.TABLE1
    beta = b.k / b.m
    x, v = cf.advance(b, F, Fb, theta, 0.0, v0, h)
    if theta:
        alpha = b.g * math.sin(theta) - b.Cr * b.g * math.cos(theta)
        w, _ = accelerating(0.0, alpha, beta, h)
        assert v == pytest.approx(-float(w), rel=1e-12)
    elif F > 0:
        v_ref, _ = accelerating(v0, (F - b.Cr * b.m * b.g) / b.m, beta, h)
        assert v == pytest.approx(float(v_ref), rel=1e-12)
    else:
        v_ref, x_ref, _, _ = decelerating(v0, (Fb + b.Cr * b.m * b.g) / b.m, beta, h)
        assert v == pytest.approx(float(v_ref), rel=1e-12, abs=1e-12)
        assert x == pytest.approx(float(x_ref), rel=1e-12)
