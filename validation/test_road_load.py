"""Issue 15's road-load extensions against an independent ODE solution.

The FMU (through fmpy) and the Python closed form (`closed_form.advance_road_load`) are both held
to scipy's `solve_ivp` (DOP853, rtol 1e-12), which integrates

    (m + m_rot) dv/dt = F_t - F_b sgn(v) - m g sin(theta) - Cr m g cos(theta) sgn(v) - F1 v
                        - k (v + v_wind)|v + v_wind|

numerically, with a terminal event at every stop and the standstill rule (static friction
against the driving force less the wind's force on the parked car) applied between the
segments. It shares nothing with either closed form but the equation.

Scenarios: head- and tailwinds (a tailwind faster than the car, so that the air speed passes
zero), rotating mass, linear term, slopes; stops, roll-backs, a parked car pushed off by a gale
and one held against it by its brake. Communication steps from 1 ms to 10 s. Agreement: 1e-8
relative to max(1, |value|) (m, m/s).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

import closed_form as cf
import vehicle as V

scipy_integrate = pytest.importorskip("scipy.integrate")

TOL = 1e-8
PIECE_S = 10.0
STEPS = [1e-3, 1e-2, 0.1, 1.0, 10.0]

#: (parameters, v0, pieces of PIECE_S seconds each: (F_traction, F_brake, theta, v_wind)).
SCENARIOS = {
    "headwind_climb_stop_rollback_gale": (
        dict(m_rot=60.0, F1=12.0), 0.0, [
            (2000.0, 0.0, 0.03, 8.0),     # climb into a headwind
            (2500.0, 0.0, 0.0, 8.0),
            (0.0, 0.0, 0.2, 8.0),         # coast up a steep hill: stop, roll back (gravity wins)
            (0.0, 3000.0, 0.05, 8.0),     # the brake stops the roll-back and holds
            (0.0, 0.0, 0.0, -25.0),       # parked, brake off: a tailwind gale pushes it off
            (0.0, 500.0, 0.0, -25.0),     # the brake stops it and holds it against the gale
            (2500.0, 0.0, -0.02, -8.0),   # downhill with a tailwind: air speed through zero
            (0.0, 2500.0, 0.0, 15.0),     # brake into a headwind to a stop; held
        ]),
    "f1_only_no_wind": (
        dict(F1=25.0), 5.0, [
            (2400.0, 0.0, 0.0, 0.0),
            (800.0, 0.0, 0.02, 0.0),
            (0.0, 1200.0, 0.0, 0.0),
            (0.0, 0.0, 0.08, 0.0),
            (0.0, 0.0, -0.06, 0.0),
        ]),
    "rotating_mass_hills_tailwind": (
        dict(m_rot=120.0, m=1300.0), 0.0, [
            (2500.0, 0.0, 0.1, -3.0),
            (0.0, 0.0, 0.1, -3.0),        # stop on the hill and roll back
            (0.0, 0.0, -0.04, 6.0),
            (1800.0, 200.0, 0.0, -30.0),  # a tailwind faster than the car for a while
            (0.0, 7000.0, 0.0, 0.0),
        ]),
}


def _body(params: dict) -> cf.Body:
    return cf.Body(**params)


def ivp_piece(body: cf.Body, u, x: float, v: float, T: float, t_eval):
    """solve_ivp over one piece of held inputs from (x, v): the states at t_eval (within
    [0, T], sorted) and at T."""
    F_t, F_b, theta, vw = u
    slope, roll = body.m * body.g * math.sin(theta), body.Cr * body.m * body.g * math.cos(theta)
    d, resist, k, me, f1 = F_t - slope, F_b + roll, body.k, body.me, body.F1
    out = []
    pending = list(t_eval)
    t = 0.0
    while True:
        if t >= T:
            return out + [(x, v)] * len(pending), (x, v)
        if v == 0.0:
            ds = d - k * vw * abs(vw)
            if abs(ds) <= resist:  # held for the rest of the piece
                out += [(x, 0.0)] * len(pending)
                return out, (x, 0.0)
            s = 1.0 if ds > 0.0 else -1.0
        else:
            s = 1.0 if v > 0.0 else -1.0

        def rhs(_t, y, s=s):
            q = y[1] + vw
            return [y[1], (d - s * resist - f1 * y[1] - k * q * abs(q)) / me]

        def stop(_t, y, s=s):
            return s * y[1]

        stop.terminal, stop.direction = True, -1.0
        sol = scipy_integrate.solve_ivp(rhs, (t, T), [x, v], method="DOP853", rtol=1e-12,
                                        atol=1e-12, events=stop,
                                        t_eval=[te for te in pending if te >= t])
        n = len(sol.t)
        if n:
            out += list(zip(sol.y[0], sol.y[1]))
        pending = pending[n:]
        if sol.status == 1:  # a stop: on to the standstill rule
            t = float(sol.t_events[0][0])
            x, v = float(sol.y_events[0][0][0]), 0.0
            continue
        assert sol.status == 0, sol.message
        assert not pending and n and sol.t[-1] == T
        x, v = float(sol.y[0][-1]), float(sol.y[1][-1])
        return out, (x, v)


def reference(body: cf.Body, v0: float, pieces, h: float):
    """solve_ivp at the communication points k h of the whole scenario."""
    n = round(PIECE_S / h)
    x, v = 0.0, v0
    xs, vs = [], []
    for u in pieces:
        pts, (x, v) = ivp_piece(body, u, x, v, PIECE_S, [j * h for j in range(1, n + 1)])
        xs += [p[0] for p in pts]
        vs += [p[1] for p in pts]
    return np.array(xs), np.array(vs)


def fmu_run(fmu_dir, model_description, params: dict, v0: float, pieces, h: float):
    n = round(PIECE_S / h)
    xs, vs = [], []
    with V.Slave(fmu_dir, model_description, start_values={**params, "v0": v0}) as s:
        t = 0.0
        for F_t, F_b, theta, vw in pieces:
            s.set(F_traction=F_t, F_brake=F_b, theta=theta, v_wind=vw)
            for _ in range(n):
                s.step(h, t)
                t += h
                x, v = s.get("x", "v")
                xs.append(x)
                vs.append(v)
    return np.array(xs), np.array(vs)


def closed_form_run(body: cf.Body, v0: float, pieces, h: float):
    n = round(PIECE_S / h)
    x, v = 0.0, v0
    xs, vs = [], []
    for F_t, F_b, theta, vw in pieces:
        for _ in range(n):
            x, v = cf.advance(body, F_t, F_b, theta, x, v, h, vw)
            xs.append(x)
            vs.append(v)
    return np.array(xs), np.array(vs)


def rel_error(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))))


@pytest.fixture(scope="module")
def references():
    """solve_ivp once per scenario and step (the 1 ms run is the costly one)."""
    cache = {}

    def get(name, h):
        if (name, h) not in cache:
            params, v0, pieces = SCENARIOS[name]
            cache[(name, h)] = reference(_body(params), v0, pieces, h)
        return cache[(name, h)]
    return get


@pytest.mark.parametrize("h", STEPS)
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_fmu_agrees_with_solve_ivp(fmu_dir, model_description, references, name, h):
    params, v0, pieces = SCENARIOS[name]
    x_ref, v_ref = references(name, h)
    x, v = fmu_run(fmu_dir, model_description, params, v0, pieces, h)
    assert x.shape == x_ref.shape
    err_x, err_v = rel_error(x, x_ref), rel_error(v, v_ref)
    print(f"{name} h = {h}: FMU vs solve_ivp x {err_x:.1e}, v {err_v:.1e}")
    assert err_x <= TOL and err_v <= TOL, (err_x, err_v)


@pytest.mark.parametrize("h", [1e-2, 1.0, 10.0])
@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_python_closed_form_agrees_with_solve_ivp(references, name, h):
    params, v0, pieces = SCENARIOS[name]
    x_ref, v_ref = references(name, h)
    x, v = closed_form_run(_body(params), v0, pieces, h)
    err_x, err_v = rel_error(x, x_ref), rel_error(v, v_ref)
    print(f"{name} h = {h}: closed form vs solve_ivp x {err_x:.1e}, v {err_v:.1e}")
    assert err_x <= TOL and err_v <= TOL, (err_x, err_v)


def test_scenarios_exercise_every_event(references):
    """The scenarios do what their comments say: stops, roll-backs, a parked car pushed off by
    the wind and held against it, the air speed through zero."""
    params, v0, pieces = SCENARIOS["headwind_climb_stop_rollback_gale"]
    _, v = references("headwind_climb_stop_rollback_gale", 0.1)
    per = round(PIECE_S / 0.1)
    piece = [v[i * per:(i + 1) * per] for i in range(len(pieces))]
    assert piece[2].min() < 0.0, "rolls back after stopping on the hill"
    assert piece[3][-1] == 0.0, "the brake holds it"
    assert piece[4][-1] > 0.0, "the tailwind gale pushes the parked car off"
    assert piece[5][-1] == 0.0, "held against the gale by the brake"
    assert (piece[6] + pieces[6][3] < 0.0).any() and (piece[6] + pieces[6][3] > 0.0).any(), \
        "the air speed passes zero"
    assert piece[7][-1] == 0.0, "stops into the headwind and is held"


def test_generic_closed_form_is_the_paper_closed_form_on_defaults():
    """The extended closed form with every extension at zero against the paper's branches."""
    rng = np.random.default_rng(15)
    worst = 0.0
    for _ in range(2000):
        body = cf.Body(m=rng.uniform(800, 3000))
        F_t = rng.choice([0.0, rng.uniform(0, 5000)])
        F_b = rng.choice([0.0, 0.0, rng.uniform(0, 8000)])
        theta = rng.choice([0.0, rng.uniform(-0.2, 0.2)])
        v = rng.choice([0.0, rng.uniform(-5, 40)])
        h = 10 ** rng.uniform(-3, 2)
        a = cf.advance(body, F_t, F_b, theta, 0.0, v, h)
        b = cf.advance_road_load(body, F_t, F_b, theta, 0.0, v, h)
        worst = max(worst, max(abs(p - q) / max(1.0, abs(p)) for p, q in zip(a, b)))
    assert worst < 1e-11, worst


def test_set_takes_the_new_parameters(fmu_dir, model_description):
    """The suite's --set (parse_sets, resolve) reaches m_rot and F1, and the body it reads back
    carries them."""
    sets = V.parse_sets(model_description, ["m_rot=45", "F1=7.5", "Cr=0.011"])
    assert sets == {"m_rot": 45.0, "F1": 7.5, "Cr": 0.011}
    r = V.resolve(fmu_dir, model_description, sets)
    assert (r.body.m_rot, r.body.F1, r.body.Cr) == (45.0, 7.5, 0.011)
    with pytest.raises(V.UsageError):
        V.parse_sets(model_description, ["m_rott=1"])
