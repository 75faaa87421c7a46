"""Shared fixtures: the FMU under test, and the optional pieces of the repo around the suite.

The suite is a template: copy validation/ anywhere and run
`VEHICLE_BODY_FMU=/path/other.fmu python -m pytest validation`. What needs more than the FMU
skips with the reason: the Rust binary (`VEHICLE_BODY_BIN`, else target/release/vehicle-body of
the repo), the XML source and the JSON Schema of the repo, and the drive cycles
(`VEHICLE_BODY_CYCLES`, a cycles/ beside the suite, or the repo's cycles/).
"""
import os
from pathlib import Path

import pytest

import vehicle as V

ROOT = V.ROOT


def _packaged(env: str, relative: str) -> str:
    """The FMU `env` names, else `relative` in the repo's fmus/; fails when it is not there."""
    path = Path(os.environ.get(env, ROOT / "fmus" / relative))
    if not path.exists():
        pytest.fail(f"{path} does not exist: set {env}, or in the repo run "
                    f"`cargo run --release -- package` first")
    return str(path)


def _extracted(path: str, tmp_path_factory) -> str:
    """The FMU extracted once; `simulate_fmu`, `FMU2Slave` and `FMU3Slave` accept the directory."""
    from fmpy import extract

    return str(extract(path, tmp_path_factory.mktemp(Path(path).name)))


def _archive_fixtures(env: str, relative: str):
    """The session fixtures of one packaged archive: its path (`_packaged`), its model
    description, and its directory extracted once (`_extracted`)."""

    @pytest.fixture(scope="session")
    def path() -> str:
        return _packaged(env, relative)

    @pytest.fixture(scope="session")
    def description():
        from fmpy import read_model_description

        return read_model_description(_packaged(env, relative))

    @pytest.fixture(scope="session")
    def extracted(tmp_path_factory) -> str:
        return _extracted(_packaged(env, relative), tmp_path_factory)

    return path, description, extracted


fmu_path, model_description, fmu_dir = _archive_fixtures("VEHICLE_BODY_FMU", "VehicleBody.fmu")
# The FMI 3.0 archive (issue #17), the same binary as the FMI 2.0 one.
fmu3_path, md3, fmu3_dir = _archive_fixtures("VEHICLE_BODY_FMU3", "fmi3/VehicleBody.fmu")


@pytest.fixture(scope="session")
def vehicle_body_bin() -> Path:
    """The project's CLI (`cargo build --release`); skips outside the repo."""
    path = Path(os.environ.get("VEHICLE_BODY_BIN", ROOT / "target" / "release" / "vehicle-body"))
    if not path.exists():
        pytest.skip(f"needs the Rust binary {path} (set VEHICLE_BODY_BIN, or run "
                    f"`cargo build --release` in the repo)")
    return path


@pytest.fixture(scope="session")
def udds120(tmp_path_factory) -> Path:
    """The first 120 s of UDDS as a cycle file (the sweep tests' short cycle)."""
    d = tmp_path_factory.mktemp("cycles")
    lines = (V.CYCLES_DIR / "udds.csv").read_text().splitlines()[:122]
    (d / "udds120.csv").write_text("\n".join(lines) + "\n")
    return d / "udds120.csv"


@pytest.fixture(scope="session")
def repo_file():
    """A file of the repo around the suite, or a skip saying which is missing."""
    def get(relative: str) -> Path:
        path = ROOT / relative
        if not path.is_file():
            pytest.skip(f"needs {relative} of the vehicle-body repo (not beside this copy)")
        return path

    return get


# A built-in cycle that is not there (a copy of the suite without cycles/) skips, with the reason,
# wherever the test or its fixture reads it: the same wrapper around the set-up and the call.
@pytest.hookimpl(wrapper=True)
def pytest_runtest_setup(item):
    try:
        return (yield)
    except V.CycleNotFound as e:
        pytest.skip(str(e))


pytest_runtest_call = pytest_runtest_setup


@pytest.fixture(scope="session")
def verify_run(vehicle_body_bin, fmu_path, tmp_path_factory):
    """`vehicle-body verify --fmu FMU ARGS...` once per argument list (cached):
    (exit status, summary.json as a dict or None, stdout)."""
    import json
    import subprocess

    cache = {}

    def run(*args):
        if args not in cache:
            out = tmp_path_factory.mktemp("verify")
            res = subprocess.run([str(vehicle_body_bin), "verify", "--fmu", fmu_path,
                                  "--out", str(out), *args],
                                 capture_output=True, text=True, timeout=600)
            summary = out / "summary.json"
            cache[args] = (res.returncode,
                           json.loads(summary.read_text()) if summary.exists() else None,
                           res.stdout + res.stderr)
        return cache[args]

    return run
