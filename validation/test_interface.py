"""The FMU's interface as an importer sees it: `fmpy validate`, variables, units, capabilities.

The expected variables are the interface snapshot, tests/data/interface/VehicleBody.txt (the
one written-out copy of the interface, checked against the XML by tests/interface.rs): fmpy
reads the packaged FMU, and a change of the interface that the snapshot does not record fails.
"""
import re
import subprocess
import sys
import zipfile

import pytest
from fmpy.fmi2 import FMU2Slave

from vehicle import LIMITS, TABLE1

GUID_RE = re.compile(r"^\{[0-9a-f]{8}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{4}-[0-9a-f]{12}\}$")

SNAPSHOT = "tests/data/interface/VehicleBody.txt"


def read_snapshot(path):
    """The snapshot's variables (name: row, `-` read as None, in its order) and its Outputs
    section (name: dependency names, in its order)."""
    lines = path.read_text().splitlines()
    start = next(i for i, line in enumerate(lines) if line.split()[:2] == ["name", "vr"])
    header = lines[start].split()
    variables = {}
    for line in lines[start + 1:]:
        if not line.strip():
            break
        row = {k: (None if x == "-" else x) for k, x in zip(header, line.split())}
        row["type"] = row["type"].split("(")[0]
        variables[row["name"]] = row
    outputs = {}
    section = lines.index("Outputs (name: dependencies)")
    for line in lines[section + 1:]:
        if not line.strip():
            break
        name, deps = line.strip().split(": ", 1)
        outputs[name] = [] if deps == "(none)" else deps.split()
    return variables, outputs


@pytest.fixture(scope="module")
def snapshot(repo_file):
    return read_snapshot(repo_file(SNAPSHOT))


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


def test_variables_match_the_interface_snapshot(model_description, snapshot):
    variables, _ = snapshot
    got = {v.name: v for v in model_description.modelVariables}
    assert list(got) == list(variables), "variables (or their order) differ from the snapshot"
    for name, want in variables.items():
        v = got[name]
        assert (v.type, v.causality, v.variability) == \
            (want["type"], want["causality"], want["variability"]), name
        assert v.valueReference == int(want["vr"]), name
        assert v.unit == want["unit"], f"{name}: unit {v.unit!r}, expected {want['unit']!r}"
        start = want["start"]
        if start is None:
            assert v.start is None, f"{name} is calculated and must have no start value"
        elif v.type == "Real":
            assert float(v.start) == float(start), name
        else:
            assert str(v.start).lower() == start, name
        assert _num(v.min) == _num(want["min"]), f"{name}: min {v.min}"
        assert _num(v.max) == _num(want["max"]), f"{name}: max {v.max}"
    value_refs = [(v.type, v.valueReference) for v in model_description.modelVariables]
    assert len(set(value_refs)) == len(value_refs), "value references must be unique per type"


def test_output_dependencies_match_the_interface_snapshot(model_description, snapshot):
    _, outputs = snapshot
    got = {u.variable.name: [d.name for d in u.dependencies] for u in model_description.outputs}
    assert got == outputs


def test_snapshot_reader_sees_a_changed_interface(repo_file, tmp_path):
    """The comparison can fail: a snapshot with one unit changed is another interface."""
    text = repo_file(SNAPSHOT).read_text()
    changed = tmp_path / "changed.txt"
    changed.write_text(text.replace("  N  ", "  kN ", 1))
    assert read_snapshot(changed)[0] != read_snapshot(repo_file(SNAPSHOT))[0]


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
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert [u.variable.name for u in md.outputs] == outputs, "ModelStructure/Outputs: all, in order"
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
