"""Where the repository, its examples and the shared assets are, named once for every test and harness.

Import these (``from tests.paths import ASSETS``) rather than counting ``parents[...]`` of a test file:
the shared assets are a sibling of the repository root, ``../shared/assets``.
"""
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = ROOT.parent / "shared" / "assets"
EXAMPLES = ROOT / "inei" / "examples"      # the repository's examples/ links to it
