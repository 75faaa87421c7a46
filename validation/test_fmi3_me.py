"""FMI 3.0 Model Exchange (fmus/fmi3/VehicleBody.fmu, issue #17) through fmpy, against the FMI 2.0
Model Exchange of the same binary.

The FMI 3 glue passes every Model Exchange call to the FMI 2 glue, so CVode sees the same
right-hand side, event indicators and event updates in both versions: the runs are compared bit
for bit, and against the closed form with test_model_exchange.py's bounds and helpers.
"""
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

import closed_form as cf
import vehicle as V
from test_model_exchange import (STOP_TOL, assert_follows_the_closed_form, derivative_pairs,
                                 energy_names, me, state_events)


def _model_exchange(fmu: str) -> dict:
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root.find("ModelExchange").attrib


def test_model_exchange_is_declared_as_in_fmi2(fmu_path, fmu3_path, md3, model_description):
    me2, me3 = _model_exchange(fmu_path), _model_exchange(fmu3_path)
    for a, b in [("modelIdentifier",) * 2,
                 ("canGetAndSetFMUstate", "canGetAndSetFMUState"),
                 ("canSerializeFMUstate", "canSerializeFMUState"),
                 ("providesDirectionalDerivative", "providesDirectionalDerivatives")]:
        assert me2[a] == me3[b], a
    assert (me2["completedIntegratorStepNotNeeded"] == "true") == \
        (me3["needsCompletedIntegratorStep"] == "false")
    assert [(d.variable.name, d.variable.derivative.name) for d in md3.derivatives] == \
        derivative_pairs(model_description)
    assert len(md3.eventIndicators) == 1


def _bits_equal(a, b, cols):
    return all(np.array_equal(np.asarray(a[c]).view(np.uint64), np.asarray(b[c]).view(np.uint64))
               for c in cols)


@pytest.mark.parametrize("name", list(V.CYCLES))
def test_cycles_are_fmi2_model_exchange_bit_for_bit(fmu_dir, model_description, fmu3_dir, md3,
                                                     name):
    """The cycle's demand forces as zero-order-hold inputs, CVode at test_model_exchange.RTOL
    (1e-8) in both versions: the same rows (events included), bit for bit; and the closed form
    (the Co-Simulation) within test_model_exchange.py's bounds."""
    cycle = V.read_cycle(name)
    inputs = V.open_loop_inputs(V.demand(cycle))
    kw = dict(stop_time=cycle.duration, output_interval=1.0, input=inputs)
    r3 = me(fmu3_dir, md3, **kw)
    r2 = me(fmu_dir, model_description, **kw)
    assert len(r3) == len(r2) > cycle.duration
    assert _bits_equal(r3, r2, ["time", "v", "x", "a"] + energy_names(md3)), name
    assert_follows_the_closed_form(r3, fmu_dir, model_description, **kw)


def test_a_braking_stop_is_located_and_held(fmu3_dir, md3):
    """The stop where the closed form puts it, held at v = 0 exactly: FMI 3's event handling
    in fmpy (fmi3UpdateDiscreteStates, fmi3GetEventIndicators) works."""
    body, fb, v0 = V.TABLE1, 3000.0, 20.0
    t_stop, x_stop = cf.stop_time_and_distance(-(fb + body.Cr * body.m * body.g) / body.m,
                                               body.k / body.m, v0)
    got = me(fmu3_dir, md3, stop_time=20.0, output_interval=0.5,
             start_values={"v0": v0, "F_brake": fb})
    (i,) = state_events(got)
    assert abs(got["time"][i] - t_stop) < STOP_TOL, (got["time"][i], t_stop)
    after = np.arange(len(got)) >= i
    assert np.all(got["v"][after] == 0.0) and np.all(got["a"][after] == 0.0)
    assert np.abs(got["x"][after] - x_stop).max() < 1e-6 * x_stop
