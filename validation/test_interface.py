"""The FMU's interface as an importer sees it: `fmpy validate`, variables, units, capabilities.

The expected values are the FMU's interface table (the README's), written out here, not read
from the project's XML: a change of the interface must show up as a failing test.
"""
import re
import subprocess
import sys
import zipfile

import pytest
from fmpy.fmi2 import FMU2Slave

from vehicle import LIMITS, TABLE1

GUID_RE = re.compile(r"^\{[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}\}$")

# name: (type, causality, variability, unit, start, min, max); None = not declared.
HALF_PI = "1.5707963267948966"
VARIABLES = {
    "F_traction": ("Real", "input", "continuous", "N", "0", None, None),
    "F_brake": ("Real", "input", "continuous", "N", "0", "0", None),
    "theta": ("Real", "input", "continuous", "rad", "0", "-" + HALF_PI, HALF_PI),
    "m": ("Real", "parameter", "fixed", "kg", "1524", "0", None),
    "g": ("Real", "parameter", "fixed", "m/s2", "9.81", "0", None),
    "Cr": ("Real", "parameter", "fixed", None, "0.013", "0", None),
    "rho_a": ("Real", "parameter", "fixed", "kg/m3", "1.202", "0", None),
    "A_f": ("Real", "parameter", "fixed", "m2", "2.26", "0", None),
    "C_d": ("Real", "parameter", "fixed", None, "0.31", "0", None),
    "v0": ("Real", "parameter", "fixed", "m/s", "0", None, None),
    "x0": ("Real", "parameter", "fixed", "m", "0", None, None),
    "F_traction_max": ("Real", "parameter", "tunable", "N", "2500", "0", None),
    "F_brake_max": ("Real", "parameter", "tunable", "N", "7460", "0", None),
    "P_traction_max": ("Real", "parameter", "tunable", "W", "92500", "0", None),
    "clip_to_limits": ("Boolean", "parameter", "tunable", None, "false", None, None),
    "v": ("Real", "output", "continuous", "m/s", None, None, None),
    "x": ("Real", "output", "continuous", "m", None, None, None),
    "a": ("Real", "output", "continuous", "m/s2", None, None, None),
    "F_aero": ("Real", "output", "continuous", "N", None, None, None),
    "F_roll": ("Real", "output", "continuous", "N", None, None, None),
    "F_slope": ("Real", "output", "continuous", "N", None, None, None),
    "F_traction_applied": ("Real", "output", "continuous", "N", None, None, None),
    "F_brake_applied": ("Real", "output", "continuous", "N", None, None, None),
    "P_traction": ("Real", "output", "continuous", "W", None, None, None),
    "limit_exceeded": ("Boolean", "output", "discrete", None, None, None, None),
    "E_traction": ("Real", "output", "continuous", "J", None, None, None),
    "E_brake": ("Real", "output", "continuous", "J", None, None, None),
    "E_aero": ("Real", "output", "continuous", "J", None, None, None),
    "E_roll": ("Real", "output", "continuous", "J", None, None, None),
    "E_slope": ("Real", "output", "continuous", "J", None, None, None),
    # Issue 15's road-load extensions, all off by default.
    "v_wind": ("Real", "input", "continuous", "m/s", "0", "-100", "100"),
    "m_rot": ("Real", "parameter", "fixed", "kg", "0", "0", None),
    "F1": ("Real", "parameter", "fixed", "N.s/m", "0", "0", None),
    "E_F1": ("Real", "output", "continuous", "J", None, None, None),
    "P_brake": ("Real", "output", "continuous", "W", None, None, None),
    "P_aero": ("Real", "output", "continuous", "W", None, None, None),
    "P_roll": ("Real", "output", "continuous", "W", None, None, None),
    "P_slope": ("Real", "output", "continuous", "W", None, None, None),
    "P_F1": ("Real", "output", "continuous", "W", None, None, None),
}

# The SI base-unit exponents of every unit used (kg, m, s, rad).
UNITS = {
    "N": dict(kg=1, m=1, s=-2),
    "W": dict(kg=1, m=2, s=-3),
    "kg": dict(kg=1),
    "m": dict(m=1),
    "m/s": dict(m=1, s=-1),
    "m/s2": dict(m=1, s=-2),
    "m2": dict(m=2),
    "kg/m3": dict(kg=1, m=-3),
    "rad": dict(rad=1),
    "J": dict(kg=1, m=2, s=-2),
    "N.s/m": dict(kg=1, s=-1),
}


def _num(text):
    return None if text is None else float(text)


def test_fmpy_validate_command_reports_no_problems(fmu_path):
    """The command a user's CI would run: `fmpy validate` exits 0 and finds no problems."""
    res = subprocess.run([sys.executable, "-m", "fmpy", "validate", fmu_path],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "No problems found." in res.stdout


def test_variables_match_the_design_table(model_description):
    got = {v.name: v for v in model_description.modelVariables}
    assert list(got) == list(VARIABLES), "variables (or their order) differ from the interface table"
    for name, (ty, causality, variability, unit, start, lo, hi) in VARIABLES.items():
        v = got[name]
        assert (v.type, v.causality, v.variability) == (ty, causality, variability), name
        assert v.unit == unit, f"{name}: unit {v.unit!r}, expected {unit!r}"
        if start is None:
            assert v.start is None, f"{name} is calculated and must have no start value"
        elif ty == "Real":
            assert float(v.start) == float(start), name
        else:
            assert str(v.start).lower() == start, name
        assert _num(v.min) == _num(lo), f"{name}: min {v.min}"
        assert _num(v.max) == _num(hi), f"{name}: max {v.max}"
    value_refs = [(v.type, v.valueReference) for v in model_description.modelVariables]
    assert len(set(value_refs)) == len(value_refs), "value references must be unique per type"


def test_the_suite_uses_the_fmus_defaults(model_description):
    """The Python demand and driver use the same Table 1 values and limits as the FMU."""
    start = {v.name: float(v.start) for v in model_description.modelVariables
             if v.causality == "parameter" and v.type == "Real"}
    for name in ["m", "g", "Cr", "rho_a", "A_f", "C_d"]:
        assert start[name] == getattr(TABLE1, name), name
    assert (start["F_traction_max"], start["F_brake_max"], start["P_traction_max"]) == \
        (LIMITS.traction, LIMITS.brake, LIMITS.power)


def test_unit_definitions_declare_every_unit_in_si(model_description):
    defined = {u.name: u for u in model_description.unitDefinitions}
    used = {v.unit for v in model_description.modelVariables if v.unit is not None}
    assert used <= set(defined), f"units used but not defined: {used - set(defined)}"
    assert set(defined) == set(UNITS)
    for name, exponents in UNITS.items():
        base = defined[name].baseUnit
        assert base is not None, name
        for si in ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]:
            assert getattr(base, si) == exponents.get(si, 0), f"{name}: exponent of {si}"
        assert (base.factor, base.offset) == (1.0, 0.0), name


def test_capabilities_and_identity(model_description, fmu_path):
    md = model_description
    assert md.fmiVersion == "2.0"
    assert md.modelName == "VehicleBody"
    assert GUID_RE.match(md.guid), md.guid
    # Model Exchange from the same binary (test_model_exchange.py runs it).
    me = md.modelExchange
    assert me is not None and me.modelIdentifier == md.coSimulation.modelIdentifier
    assert me.canGetAndSetFMUstate is True and me.canSerializeFMUstate is True
    assert me.providesDirectionalDerivative is True
    assert me.needsCompletedIntegratorStep is False  # completedIntegratorStepNotNeeded="true"
    assert md.numberOfEventIndicators == 1
    cs = md.coSimulation
    assert cs.modelIdentifier == "VehicleBody"
    assert cs.canHandleVariableCommunicationStepSize is True
    assert cs.canGetAndSetFMUstate is True
    assert cs.canSerializeFMUstate is True
    assert cs.canNotUseMemoryManagementFunctions is True
    assert cs.needsExecutionTool is False
    assert cs.canBeInstantiatedOnlyOncePerProcess is False
    assert cs.canInterpolateInputs is False
    assert cs.maxOutputDerivativeOrder == 0
    assert cs.canRunAsynchronuously is False
    assert cs.providesDirectionalDerivative is True
    assert "0.013" in md.description, "the description must say why Cr = 0.013"
    categories = {c.name for c in md.logCategories}
    assert {"logEvents", "logStatusWarning", "logStatusError", "logStatusFatal",
            "logCalls"} <= categories
    outputs = [u.variable.name for u in md.outputs]
    assert outputs == [n for n, spec in VARIABLES.items() if spec[1] == "output"]
    with zipfile.ZipFile(fmu_path) as z:
        names = set(z.namelist())
    assert "binaries/linux64/VehicleBody.so" in names, "modelIdentifier.so, no lib prefix"


def test_packaged_model_description_is_the_source(fmu_path, repo_file):
    """The FMU carries modelDescription/modelDescription.xml byte for byte (one source of truth)."""
    source = repo_file("modelDescription/modelDescription.xml")
    with zipfile.ZipFile(fmu_path) as z:
        packaged = z.read("modelDescription.xml")
    assert packaged == source.read_bytes()


def test_instantiate_checks_the_guid(fmu_dir, model_description):
    """fmi2Instantiate accepts the XML's GUID and returns NULL for any other."""
    md = model_description
    good = FMU2Slave(guid=md.guid, unzipDirectory=fmu_dir,
                     modelIdentifier=md.coSimulation.modelIdentifier, instanceName="good")
    good.instantiate()
    good.freeInstance()
    wrong = md.guid[:-2] + ("0}" if md.guid[-2] != "0" else "1}")
    bad = FMU2Slave(guid=wrong, unzipDirectory=fmu_dir,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    with pytest.raises(Exception, match="Failed to instantiate"):
        bad.instantiate()
    bad.freeLibrary()
