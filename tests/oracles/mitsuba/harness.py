"""Render one scene in inei and in Mitsuba as independent passes, and compare them.

Each validation test names a scene file in ``scenes/``, a pass budget for each renderer, and
calls :func:`assert_agree`. Mitsuba gets more samples than inei (it is fast), so the
comparison's noise is mostly inei's own.
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from tests.oracles.mitsuba import mitsuba_oracle as oracle
from tests.oracles.mitsuba.stats import Comparison, PassStatistics, compare, pass_statistics

SCENES = Path(__file__).resolve().parent / "scenes"
FAILURE_IMAGES = os.environ.get("INEI_VALIDATION_OUT")  # folder for images of failed comparisons


@dataclass(frozen=True)
class Budget:
    """K passes of ``spp`` samples per pixel each."""

    passes: int
    spp: int


def load(name: str, **overrides):
    """A validation scene from ``scenes/{name}.toml`` with render overrides."""
    from inei.api import apply_overrides, load_scene

    return apply_overrides(load_scene(SCENES / f"{name}.toml"), **overrides)


def render_path():
    """inei's path tracer, or a skip while it does not exist."""
    module = pytest.importorskip("inei.integrators.path", reason="inei's path tracer is not there yet")
    return module.render_path


def inei_passes(scene, budget: Budget, first_seed: int = 0) -> PassStatistics:
    render = render_path()
    images = [np.asarray(render(scene, spp=budget.spp, seed=first_seed + k).image, np.float64)
              for k in range(budget.passes)]
    return pass_statistics(np.stack(images))


def mitsuba_passes(scene, budget: Budget, first_seed: int = 10_000, **options) -> PassStatistics:
    loaded = oracle.load(scene, spp=budget.spp, **options)
    return pass_statistics(loaded.passes(budget.passes, budget.spp, first_seed))


def save_failure(name: str, a: PassStatistics, b: PassStatistics, result: Comparison) -> None:
    """Write both means and the Z map as EXR/NPY when INEI_VALIDATION_OUT names a folder."""
    if not FAILURE_IMAGES:
        return
    folder = Path(FAILURE_IMAGES)
    folder.mkdir(parents=True, exist_ok=True)
    np.save(folder / f"{name}_inei.npy", a.mean)
    np.save(folder / f"{name}_mitsuba.npy", b.mean)
    np.save(folder / f"{name}_z.npy", result.z)


def assert_agree(name: str, inei: PassStatistics, mitsuba: PassStatistics, **options) -> Comparison:
    """Fail with the comparison's report unless every region and the image mean agree."""
    result = compare(inei, mitsuba, **options)
    if not result.passed:
        save_failure(name, inei, mitsuba, result)
    assert result.passed, f"{name}: inei disagrees with Mitsuba\n" + result.report(("inei", "mitsuba"))
    return result
