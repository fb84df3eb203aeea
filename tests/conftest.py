"""Shared test fixtures; the paths themselves are named once, in :mod:`tests.paths`."""
from pathlib import Path

import pytest

from tests.paths import ASSETS


@pytest.fixture
def assets() -> Path:
    return ASSETS
