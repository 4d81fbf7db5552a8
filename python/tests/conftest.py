"""Shared fixtures: the module from the build tree (PYTHONPATH, set by ctest) and the source tree."""
import os
import pathlib

import pytest

SOURCE = pathlib.Path(os.environ.get("LM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))


@pytest.fixture
def source():
    return SOURCE


@pytest.fixture
def cli():
    path = os.environ.get("LM_CLI")
    if not path:
        pytest.skip("LM_CLI (the levelmorph binary) is not set; run through ctest")
    return path
