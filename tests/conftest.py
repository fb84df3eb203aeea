"""Shared test constants: where the repository and the shared assets are."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT.parent / "shared" / "assets"
EXAMPLES = ROOT / "examples"


@pytest.fixture
def assets() -> Path:
    return ASSETS
