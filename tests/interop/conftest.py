"""One recorded run of the node set for the whole suite (see harness.py)."""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

import harness  # noqa: E402


@pytest.fixture(scope="session")
def session():
    out = harness.ROOT / "target" / "interop"
    return harness.run_session(out)
