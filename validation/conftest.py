"""Shared fixtures: the packaged FMU (built by `scripts/test` before pytest runs)."""
import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def fmu_path() -> str:
    path = Path(os.environ.get("VEHICLE_BODY_FMU", ROOT / "fmus" / "VehicleBody.fmu"))
    if not path.exists():
        pytest.fail(f"{path} does not exist: run `cargo run --release -- package` first")
    return str(path)


@pytest.fixture(scope="session")
def model_description(fmu_path):
    from fmpy import read_model_description

    return read_model_description(fmu_path)


@pytest.fixture(scope="session")
def fmu_dir(fmu_path, tmp_path_factory) -> str:
    """The FMU extracted once; `simulate_fmu` and `FMU2Slave` accept the directory."""
    from fmpy import extract

    return str(extract(fmu_path, tmp_path_factory.mktemp("VehicleBody.fmu")))


@pytest.fixture(scope="session")
def vehicle_body_bin() -> Path:
    """The project's CLI (`cargo run --release -- package` builds it next to the FMU)."""
    path = Path(os.environ.get("VEHICLE_BODY_BIN", ROOT / "target" / "release" / "vehicle-body"))
    if not path.exists():
        pytest.fail(f"{path} does not exist: run `cargo build --release` first")
    return path
