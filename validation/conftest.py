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
