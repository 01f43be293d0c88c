import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "build" / "ws" / "devel" / "lib" / "cmhanet_ros"
DATA = ROOT / "test" / "data"


@pytest.fixture(scope="session")
def tool():
    def path(name):
        exe = BIN / name
        if not exe.exists():
            pytest.fail(f"{exe} is missing: run `make build` first")
        return str(exe)
    return path


@pytest.fixture(scope="session")
def data():
    return DATA
