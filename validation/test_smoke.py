"""fmpy validates the FMU and runs it; the result follows the closed-form solution.

The reference here is written from the physics alone (tanh solution of m dv/dt = F - R - k v^2),
independently of the Rust code.
"""
import math

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

M, G, CR, RHO, AF, CD = 1524.0, 9.81, 0.013, 1.202, 2.26, 0.31
K = 0.5 * RHO * CD * AF


def accel_from_rest(force, t):
    """Speed and distance from rest under a constant traction force on the flat."""
    alpha = (force - CR * M * G) / M
    beta = K / M
    vt = math.sqrt(alpha / beta)
    w = math.sqrt(alpha * beta)
    # log(cosh z) = log1p(cosh z - 1) = log1p(2 sinh^2(z/2)): no cancellation for small z.
    return vt * math.tanh(w * t), math.log1p(2.0 * math.sinh(w * t / 2.0) ** 2) / beta


def test_fmpy_validate_reports_no_problems(fmu_path):
    problems = validate_fmu(fmu_path)
    assert problems == [], "\n".join(problems)


def test_model_description_has_the_design_variables(fmu_path):
    md = read_model_description(fmu_path)
    names = {v.name: v for v in md.modelVariables}
    for name in ["F_traction", "F_brake", "theta"]:
        assert names[name].causality == "input"
    for name in ["m", "g", "Cr", "rho_a", "A_f", "C_d", "v0", "x0",
                 "F_traction_max", "F_brake_max", "P_traction_max"]:
        assert names[name].causality == "parameter"
    for name in ["v", "x", "a", "F_aero", "F_roll", "F_slope"]:
        assert names[name].causality == "output"
    assert float(names["Cr"].start) == 0.013
    cs = md.coSimulation
    assert cs.modelIdentifier == "VehicleBody"
    assert cs.canHandleVariableCommunicationStepSize
    assert cs.canGetAndSetFMUstate and cs.canSerializeFMUstate


def test_simulation_follows_closed_form_at_any_step(fmu_path):
    force = 2000.0
    worst = 0.0
    for step in [1e-3, 0.01, 0.1, 1.0, 7.0]:
        stop = 70.0
        res = simulate_fmu(fmu_path, stop_time=stop, output_interval=step,
                           start_values={"F_traction": force}, output=["v", "x"])
        for t, v, x in zip(res["time"], res["v"], res["x"]):
            ve, xe = accel_from_rest(force, t)
            if t > 0:
                worst = max(worst, abs(v - ve) / ve, abs(x - xe) / xe)
    assert worst < 1e-9, f"worst relative error {worst:.3e}"
