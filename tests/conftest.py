"""Shared fixtures (helpers in recordings.py)."""
import pytest

from recordings import Recording, make_recording


@pytest.fixture(scope="session")
def water_avi(tmp_path_factory) -> Recording:
    return make_recording(tmp_path_factory.mktemp("rec") / "water.avi")
