"""`vehicle-body verify`'s summary.json: valid against its JSON Schema, and its demand readings
equal to the Python definition (`vehicle.demand_peaks`) on every shipped cycle."""
import copy
import json

import pytest

import vehicle as V

SCHEMA = "crates/vehicle-verify/summary.schema.json"


@pytest.fixture(scope="module")
def validator(repo_file):
    jsonschema = pytest.importorskip("jsonschema")
    schema = json.loads(repo_file(SCHEMA).read_text())
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _errors(validator, doc):
    return [f"{'/'.join(map(str, e.path))}: {e.message}" for e in validator.iter_errors(doc)]


@pytest.mark.parametrize("args", [(), ("--strict", "--step", "0.1"),
                                  ("--set", "Cr=0.31", "--cycle", "hwfet", "--step", "0.1")],
                         ids=["defaults", "strict", "Cr=0.31"])
def test_summary_json_is_valid_against_its_schema(validator, verify_run, args):
    status, summary, text = verify_run(*args)
    assert status in (0, 1), text
    assert _errors(validator, summary) == []


def test_the_schema_rejects_what_it_should(validator, verify_run):
    """The schema can fail: each mutation of a real summary is caught."""
    _, summary, _ = verify_run()
    finding = summary["cycles"]["udds"]["findings"][0]
    assert finding["kind"] == "limit_exceeded" and "by_N" in finding
    mutations = {
        "schema_version": lambda d: d.update(schema_version=2),
        "verdict": lambda d: d["cycles"]["udds"].update(verdict="maybe"),
        "pass with reasons": lambda d: d["cycles"]["hwfet"]["reasons"].append("x"),
        "finding without by": lambda d: d["cycles"]["udds"]["findings"][0].pop("by_N"),
        "by_W on a force": lambda d: d["cycles"]["udds"]["findings"][0].update(by_W=1.0),
        "no sample reading": lambda d: d["cycles"]["udds"]["demand"].pop(
            "peak_traction_sample_N"),
        "sha256": lambda d: d["fmu"].update(sha256="abc"),
        "no platforms": lambda d: d["fmu"].pop("platforms"),
    }
    for what, mutate in mutations.items():
        doc = copy.deepcopy(summary)
        mutate(doc)
        assert _errors(validator, doc), f"the schema accepts {what}"


@pytest.mark.parametrize("args", [(), ("--set", "Cr=0.02", "--set", "theta=0.01",
                                       "--set", "m=1700"),
                                  ("--set", "m_rot=50", "--set", "F1=8")],
                         ids=["defaults", "Cr,theta,m", "m_rot,F1"])
def test_python_and_rust_read_the_demand_alike(verify_run, args):
    """One demand definition: both readings (exact and at the samples) to 0.01 N, at the same
    times, on every shipped cycle."""
    status, summary, text = verify_run("--step", "1", *args)
    assert summary is not None, text
    p = summary["parameters"]
    body = V.Body(m=p["m"], g=p["g"], Cr=p["Cr"], rho_a=p["rho_a"], A_f=p["A_f"], C_d=p["C_d"],
                  m_rot=p.get("m_rot", 0.0), F1=p.get("F1", 0.0))
    for name in V.CYCLES:
        ours = V.peaks_json(V.demand_peaks(V.read_cycle(name), body, p["theta"]))
        theirs = summary["cycles"][name]["demand"]
        for key, value in ours.items():
            if key.endswith("_t_s"):
                assert value == theirs[key], (name, key)
            else:
                assert value == pytest.approx(theirs[key], abs=0.01), (name, key)
