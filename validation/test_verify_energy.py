"""`verify`'s energy at the wheels (summary.json's `energy`, from the FMU's E_* outputs over the
closed loop) against an independent quadrature of the schedule: the force the cycle needs at
each instant of its linear interpolant, integrated over time on a fine grid. The closed loop
follows the schedule to rounding except where a limit binds (0.09 s on UDDS), so both agree to
1 %. The quadrature is written out here from Eq. 1 (not taken from vehicle.py or the FMU)."""
import numpy as np
import pytest

import vehicle as V

SUB = 200  # quadrature points per 1 s interval (midpoint rule)


def quadrature(cycle, p: dict) -> dict:
    """Traction, brake, aero and rolling work (kJ) over the schedule, and its distance (km)."""
    t, v = np.asarray(cycle.t, float), np.asarray(cycle.v, float)
    dt = np.diff(t)
    a = np.diff(v) / dt
    # Midpoints of SUB equal parts of every interval.
    frac = (np.arange(SUB) + 0.5) / SUB
    tt = t[:-1, None] + frac[None, :] * dt[:, None]
    vv = v[:-1, None] + a[:, None] * (tt - t[:-1, None])
    aa = np.broadcast_to(a[:, None], vv.shape)
    w = np.broadcast_to((dt / SUB)[:, None], vv.shape)
    moving = vv > 0
    m, g = p["m"], p["g"]
    roll = np.where(moving, p["Cr"] * m * g, 0.0)
    aero = 0.5 * p["rho_a"] * p["C_d"] * p["A_f"] * vv**2
    force = m * aa + roll + aero
    return {
        "traction_kJ": np.sum(np.maximum(force, 0) * vv * w) / 1e3,
        "brake_kJ": np.sum(np.maximum(-force, 0) * vv * w) / 1e3,
        "aero_kJ": np.sum(aero * vv * w) / 1e3,
        "roll_kJ": np.sum(roll * vv * w) / 1e3,
        "km": np.sum(vv * w) / 1e3,
    }


@pytest.mark.parametrize("name", sorted(V.CYCLES))
def test_energy_agrees_with_a_quadrature_of_the_schedule(verify_run, name):
    status, summary, text = verify_run("--step", "0.01")
    assert status == 0, text
    assert summary["parameters"].get("theta", 0.0) == 0.0
    e = summary["cycles"][name]["energy"]
    q = quadrature(V.read_cycle(name), summary["parameters"])
    for key in ("traction_kJ", "brake_kJ", "aero_kJ", "roll_kJ"):
        assert e[key] == pytest.approx(q[key], rel=0.01), (name, key, e[key], q[key])
    assert e["slope_kJ"] == 0.0
    for key, km_key in (("traction_Wh_per_km", "traction_kJ"), ("brake_Wh_per_km", "brake_kJ")):
        assert e[key] == pytest.approx(q[km_key] / 3.6 / q["km"], rel=0.01), (name, key)
    assert e["regen_share"] == pytest.approx(q["brake_kJ"] / q["traction_kJ"], rel=0.01)
    print(f"{name}: " + ", ".join(f"{k} {e[k]:.2f} vs {q[k]:.2f}"
                                  for k in ("traction_kJ", "brake_kJ", "aero_kJ", "roll_kJ")))
