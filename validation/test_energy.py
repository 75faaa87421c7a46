"""The energy outputs E_traction, E_brake, E_aero, E_roll, E_slope (J, since initialization)
through fmpy, against the work-energy theorem and an independent quadrature.

Each output is the work of one force on the car: traction work signed, brake, aero and rolling
work what they take from the car (>= 0), E_slope the potential energy gained (m g sin(theta) dx).
So with dKE = 1/2 m (v^2 - v0^2):

    dKE = E_traction - E_brake - E_aero - E_roll - E_slope

after every step, at any step size. The quadrature samples the exact trajectory of
`closed_form.advance` (which shares no code with the FMU) inside every step and integrates the
powers F_t v, F_b |v|, k |v|^3, Cr m g cos(theta) |v| and m g sin(theta) v by Simpson's rule.
"""
import math

import numpy as np
import pytest

import closed_form as cf
import vehicle as V

E_NAMES = ["E_traction", "E_brake", "E_aero", "E_roll", "E_slope"]


def random_drive(seed, n, h_lo, h_hi):
    """n steps of random length in [h_lo, h_hi] (log-uniform) with random inputs, each set held
    for about 2 s (or one step, if longer), so that hard braking reaches a stop at any step size;
    with standstill holds and roll-backs on slopes."""
    rng = np.random.default_rng(seed)
    h = np.exp(rng.uniform(math.log(h_lo), math.log(h_hi), n))
    ft, fb, theta = np.zeros(n), np.zeros(n), np.zeros(n)
    u = (0.0, 0.0, 0.0)
    for k in range(n):
        if k == 0 or rng.random() < min(1.0, h[k] / 2.0):
            u = (rng.uniform(0, 2500) if rng.random() < 0.35 else 0.0,
                 rng.uniform(500, 7460) if rng.random() < 0.5 else 0.0,
                 rng.uniform(-0.12, 0.12) if rng.random() < 0.4 else 0.0)
        ft[k], fb[k], theta[k] = u
    return h, ft, fb, theta


def balance_error(m, v0, v, e):
    """|dKE - net| relative to the energy flows, less the rounding of dKE itself."""
    dke = 0.5 * m * (v - v0) * (v + v0)
    net = e[0] - e[1] - e[2] - e[3] - e[4]
    scale = sum(abs(x) for x in e)
    floor = 2.0 * m * max(abs(v), abs(v0)) ** 2 * np.finfo(float).eps
    excess = max(abs(net - dke) - floor, 0.0)
    return 0.0 if excess == 0.0 else excess / scale


@pytest.mark.parametrize("seed,h_lo,h_hi,n", [(1, 1e-3, 1e-2, 20000), (2, 1e-2, 2.0, 2000),
                                              (3, 1.0, 100.0, 400)])
def test_energy_balance_holds_after_every_step(fmu_dir, model_description, seed, h_lo, h_hi, n):
    h, ft, fb, theta = random_drive(seed, n, h_lo, h_hi)
    v0 = 8.0
    worst, stops = 0.0, 0
    with V.Slave(fmu_dir, model_description, start_values={"v0": v0}) as s:
        assert s.get(*E_NAMES) == [0.0] * 5, "nothing has happened at initialization"
        for k in range(len(h)):
            s.set(F_traction=ft[k], F_brake=fb[k], theta=theta[k])
            before = s.get("v")[0]
            s.step(h[k])
            v = s.get("v")[0]
            stops += before != 0.0 and v == 0.0
            e = s.get(*E_NAMES)
            assert min(e[1], e[2], e[3]) >= 0.0, f"a loss below zero: {e}"
            err = balance_error(V.TABLE1.m, v0, v, e)
            assert err < 1e-9, f"step {k}: E = {e}, v = {v}: {err:.1e}"
            worst = max(worst, err)
    assert stops >= 3, "the drive must stop now and then"


def quadrature_of_step(body, ft, fb, theta, x, v, h, n=400):
    """The five energies of one held step by Simpson's rule over n sub-intervals of the exact
    trajectory (each point from the step's start, so no error accumulates)."""
    ts = np.linspace(0.0, h, n + 1)
    vs = np.array([cf.advance(body, ft, fb, theta, x, v, t)[1] if t > 0 else v for t in ts])
    mg = body.m * body.g
    powers = [ft * vs, fb * np.abs(vs), body.k * np.abs(vs) ** 3,
              body.Cr * mg * math.cos(theta) * np.abs(vs), mg * math.sin(theta) * vs]
    w = np.ones(n + 1)
    w[1:-1:2], w[2:-1:2] = 4.0, 2.0
    return [float(np.dot(w, p)) * h / (3.0 * n) for p in powers]


def test_energies_equal_a_quadrature_of_the_exact_trajectory(fmu_dir, model_description):
    h, ft, fb, theta = random_drive(4, 120, 0.05, 3.0)
    body = V.TABLE1
    quad = np.zeros(5)
    x, v = 0.0, 0.0
    with V.Slave(fmu_dir, model_description) as s:
        for k in range(len(h)):
            quad += quadrature_of_step(body, ft[k], fb[k], theta[k], x, v, h[k])
            x, v = cf.advance(body, ft[k], fb[k], theta[k], x, v, h[k])
            s.set(F_traction=ft[k], F_brake=fb[k], theta=theta[k])
            s.step(h[k])
        e = np.array(s.get(*E_NAMES))
    scale = np.abs(e).sum()
    assert e[0] > 1e4 and e[1] > 1e3, f"a real drive: {e}"
    # Simpson's rule is exact to ~1e-12 on the smooth parts; a stop inside a step is a kink
    # in v, where it loses to O(dt^2) of one sub-interval.
    np.testing.assert_allclose(quad, e, rtol=1e-6, atol=1e-9 * scale)


def test_energies_are_reset_and_have_no_direct_feedthrough(fmu_dir, model_description):
    deps = {u.variable.name: u.dependencies for u in model_description.outputs}
    for name in E_NAMES:
        # Under Model Exchange each energy is a state, so it depends on itself; on no input.
        assert [d.name for d in deps[name]] == [name], \
            f"{name} is an integral of past steps, not of the inputs now"
    with V.Slave(fmu_dir, model_description, start_values={"v0": 15.0}) as s:
        s.set(F_traction=1200.0, F_brake=100.0, theta=0.02)
        s.step(5.0)
        e = s.get(*E_NAMES)
        assert all(x != 0.0 for x in e), e
        s.set(F_traction=0.0, F_brake=3000.0)
        assert s.get(*E_NAMES) == e, "inputs set between steps do not change the energies"
        s.fmu.reset()
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        s.fmu.exitInitializationMode()
        assert s.get(*E_NAMES) == [0.0] * 5, "fmi2Reset clears the energies"
