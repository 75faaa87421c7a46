"""The FMI 3.0 archive (fmus/fmi3/VehicleBody.fmu, issue #17) through fmpy, against the FMI 2.0 one.

Both archives carry the same binary (it exports fmi2* and fmi3*), and the FMI 3 glue is the FMI 2
glue underneath; so the FMI 3 Co-Simulation must give the FMI 2 results bit for bit, and its
model description must say what the FMI 2 one says. `VEHICLE_BODY_FMU3` names another FMI 3
archive to check (fixtures in conftest.py).
"""
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

import vehicle as V

CYCLES = list(V.CYCLES)
#: The demand held over each 1 s sample, read every 0.1 s: 10 steps per sample.
STEP = 0.1


def test_fmpy_validate_finds_no_problem(fmu3_path, md3):
    assert validate_fmu(fmu3_path) == []
    assert md3.fmiVersion == "3.0"
    assert md3.coSimulation is not None and md3.modelExchange is not None
    assert md3.modelExchange.modelIdentifier == md3.coSimulation.modelIdentifier


def _co_simulation(fmu: str) -> dict:
    with zipfile.ZipFile(fmu) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root.find("CoSimulation").attrib


def test_the_model_description_says_what_the_fmi2_one_says(fmu_path, model_description,
                                                           fmu3_path, md3):
    md2 = model_description
    assert md3.guid == md2.guid  # the instantiationToken
    v2 = {v.name: v for v in md2.modelVariables}
    v3 = {v.name: v for v in md3.modelVariables}
    # FMI 3 adds the independent variable it requires, with a value reference of its own.
    assert v3.pop("time").causality == "independent"
    assert md3.modelVariables[0].name == "time"
    assert md3.modelVariables[0].valueReference not in {v.valueReference for v in v3.values()}
    # ... and the event indicators of Model Exchange, which FMI 3 lists as variables.
    z = [v3.pop(f"eventIndicator{k + 1}") for k in range(md2.numberOfEventIndicators)]
    assert [e.variable.valueReference for e in md3.eventIndicators] == \
        [v.valueReference for v in z]
    assert all(v.causality == "local" and v.variability == "continuous" for v in z)
    assert list(v3) == list(v2)
    types = {"Real": "Float64", "Boolean": "Boolean", "Integer": "Int32",
             "Enumeration": "Enumeration", "String": "String"}
    for name, a in v2.items():
        b = v3[name]
        assert types[a.type] == b.type, name
        for attr in ("valueReference", "causality", "variability", "initial", "start", "min",
                     "max", "nominal", "unit", "declaredType"):
            x, y = getattr(a, attr), getattr(b, attr)
            if attr in ("start", "min", "max", "nominal") and x is not None and a.type == "Real":
                x, y = float(x), float(y)
            assert x == y, f"{name}.{attr}: {x!r} vs {y!r}"
    by_vr = lambda us: [(u.variable.valueReference,
                         sorted(d.valueReference for d in (u.dependencies or []))) for u in us]
    assert by_vr(md3.outputs) == by_vr(md2.outputs)
    assert by_vr(md3.initialUnknowns) == by_vr(md2.initialUnknowns)
    assert by_vr(md3.derivatives) == by_vr(md2.derivatives)
    assert [(d.variable.name, d.variable.derivative.name) for d in md3.derivatives] == \
        [(d.variable.name, d.variable.derivative.name) for d in md2.derivatives]
    # The capabilities, from the XML itself: fmpy 0.3 reads FMI 3's
    # providesDirectionalDerivatives under its FMI 2 name and so misses it.
    cs2 = _co_simulation(fmu_path)
    cs3 = _co_simulation(fmu3_path)
    for a, b in [("modelIdentifier",) * 2,
                 ("canHandleVariableCommunicationStepSize",) * 2,
                 ("canGetAndSetFMUstate", "canGetAndSetFMUState"),
                 ("canSerializeFMUstate", "canSerializeFMUState"),
                 ("providesDirectionalDerivative", "providesDirectionalDerivatives"),
                 ("maxOutputDerivativeOrder",) * 2]:
        assert cs2[a] == cs3[b], a
    assert cs3["hasEventMode"] == "false"
    assert [c.name for c in md3.logCategories] == [c.name for c in md2.logCategories]
    assert {u.name for u in md3.unitDefinitions} == {u.name for u in md2.unitDefinitions}


def outputs(md):
    return [v.name for v in md.modelVariables if v.causality == "output"]


@pytest.mark.parametrize("name", CYCLES)
def test_simulate_fmu_on_the_cycles_demand_is_bit_identical_to_fmi2(name, fmu_dir,
                                                                    model_description,
                                                                    fmu3_dir, md3):
    cycle = V.read_cycle(name)
    inputs = V.open_loop_inputs(V.demand(cycle))
    runs = [simulate_fmu(d, model_description=md, fmi_type="CoSimulation",
                         stop_time=cycle.duration, step_size=STEP, output_interval=STEP,
                         input=inputs, output=outputs(md))
            for d, md in ((fmu_dir, model_description), (fmu3_dir, md3))]
    r2, r3 = runs
    assert len(r2) == len(r3) > cycle.duration / STEP
    assert r3["v"].max() > 10.0  # the car drives
    for col in ["time"] + outputs(model_description):
        a, b = np.asarray(r2[col]), np.asarray(r3[col])
        if a.dtype.kind == "f":
            assert np.array_equal(a.view(np.uint64), b.view(np.uint64)), f"{name}: {col}"
        else:
            assert np.array_equal(a.astype(bool), b.astype(bool)), f"{name}: {col}"


def _vr(md, name):
    return next(v.valueReference for v in md.modelVariables if v.name == name)


def _slave3(fmu3_dir, md3, v0=0.0):
    s = FMU3Slave(guid=md3.guid, unzipDirectory=fmu3_dir,
                  modelIdentifier=md3.coSimulation.modelIdentifier, instanceName="fmi3")
    s.instantiate()
    s.enterInitializationMode(startTime=0.0)
    s.setFloat64([_vr(md3, "v0")], [v0])
    s.exitInitializationMode()
    return s


def _slave2(fmu_dir, md2, v0=0.0):
    s = FMU2Slave(guid=md2.guid, unzipDirectory=fmu_dir,
                  modelIdentifier=md2.coSimulation.modelIdentifier, instanceName="fmi2")
    s.instantiate()
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.setReal([_vr(md2, "v0")], [v0])
    s.exitInitializationMode()
    return s


def _drive3(s, md3, t, n, h=0.1):
    """n steps of a drive with traction, braking and a slope; the time reached and v after each."""
    ft, fb, th = (_vr(md3, k) for k in ("F_traction", "F_brake", "theta"))
    v, vs = _vr(md3, "v"), []
    for k in range(n):
        s.setFloat64([ft, fb, th], [1500.0 * (k % 7 < 4), 900.0 * (k % 7 >= 5), 0.02 * (k % 3)])
        s.doStep(t, h)
        t += h
        vs.append(s.getFloat64([v])[0])
    return t, vs


def test_fmu_state_get_set_and_serialize_round_trip(fmu3_dir, md3):
    s = _slave3(fmu3_dir, md3, v0=8.0)
    t, _ = _drive3(s, md3, 0.0, 30)
    state = s.getFMUState()
    blob = s.serializeFMUState(state)
    t_end, first = _drive3(s, md3, t, 100)
    s.setFMUState(state)
    _, again = _drive3(s, md3, t, 100)
    assert first == again  # float equality: bit for bit
    # In a fresh instance, from the bytes.
    fresh = _slave3(fmu3_dir, md3)
    restored = fresh.deserializeFMUState(blob)
    fresh.setFMUState(restored)
    _, replay = _drive3(fresh, md3, t, 100)
    assert replay == first
    assert fresh.getFloat64([_vr(md3, "time")])[0] == t_end
    for slave, st in ((s, state), (fresh, restored)):
        slave.freeFMUState(st)
        slave.terminate()
        slave.freeInstance()


def test_directional_derivatives_equal_fmi2s(fmu_dir, model_description, fmu3_dir, md3):
    outs = [v.valueReference for v in model_description.modelVariables
            if v.causality == "output" and v.type == "Real"]
    ins = [v.valueReference for v in model_description.modelVariables
           if v.causality == "input"]
    for v0, u in [(20.0, [1000.0, 0.0, 0.03, 2.0]), (-1.5, [0.0, 300.0, 0.1, 0.0]),
                  (5.0, [3000.0, 0.0, 0.0, -4.0])]:
        s2, s3 = _slave2(fmu_dir, model_description, v0), _slave3(fmu3_dir, md3, v0)
        s2.setReal(ins, u)
        s3.setFloat64(ins, u)
        for seed in ([1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.3, -2.0, 5.0, 1.0]):
            d2 = s2.getDirectionalDerivative(outs, ins, seed)
            d3 = s3.getDirectionalDerivative(outs, ins, seed)
            assert d2 == d3
            assert any(d != 0.0 for d in d3)
        for s in (s2, s3):
            s.terminate()
            s.freeInstance()
