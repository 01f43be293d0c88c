import os
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
# Before any test module imports numpy or torch: the training package fixes the
# BLAS threads (training/threads.py), so no result depends on the shell's
# OMP_NUM_THREADS / OPENBLAS_NUM_THREADS.
sys.path.insert(0, str(ROOT))
import training  # noqa: E402,F401

import pytest  # noqa: E402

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
