"""Which render settings each integrator reads, and the report of those it would ignore.

A scene's ``[render]`` table is one flat set of keys shared by every integrator; each
integrator builds its own small settings tuple from the keys listed here and from no
others. A key set in the scene file (or given as an override) that the chosen integrator
does not read is reported with one warning line naming the key and the integrator. It is
a warning, not an error, because switching integrators on one scene is how the lecture's
comparisons are made (``--integrator path`` on a scene written for the local model), and
the image is still exactly what that integrator computes.
"""
from __future__ import annotations

import warnings
from typing import Iterable, Optional

from ..errors import InputWarning

SETTINGS_USED: dict[str, tuple[str, ...]] = {
    "local": ("spp", "specular", "convention", "shading", "global_ambient", "background", "local_viewer",
              "two_sided", "clamp", "separate_specular", "blinn_match", "encoding"),
    "whitted": ("spp", "seed", "sampling", "max_depth", "specular", "global_ambient", "background", "two_sided", "blinn_match",
                "encoding"),
    "path": ("spp", "seed", "sampling", "max_depth", "specular", "background", "blinn_match", "encoding"),
    "ao": ("spp", "seed", "sampling", "ao_distance", "background", "encoding"),
}
"""The render settings each integrator reads (besides ``integrator`` itself)."""


class UnusedSettingWarning(InputWarning):
    """A render setting that the chosen integrator does not read."""


def unused_settings(integrator: str, keys: Iterable[str]) -> list[str]:
    """The keys among ``keys`` that ``integrator`` does not read, sorted."""
    used = set(SETTINGS_USED[integrator]) | {"integrator"}
    return sorted(set(keys) - used)


def warn_unused_settings(integrator: str, keys: Iterable[str], file: Optional[str] = None) -> list[str]:
    """Warn once per key the integrator does not read: ``file: render.KEY: not used by the X integrator``."""
    unused = unused_settings(integrator, keys)
    for key in unused:
        where = f"{file}: " if file else ""
        warnings.warn(f"{where}render.{key}: not used by the {integrator} integrator (ignored)", UnusedSettingWarning,
                      stacklevel=3)
    return unused
