"""inei (陰影, "shading"): the classic illumination model, exactly, and a path tracer."""
import os as _os

# numba's OpenMP workers otherwise spin while they wait, taking a busy machine's cores from
# the main thread (the effect is in docs/performance.md). A caller's setting wins.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from . import _numba_cache  # noqa: E402,F401  (kernel cache stamps cover the whole package: before any @njit)
from .lights import ATTENUATION_PRESETS, DirectionalLight, PointLight, SpotLight
from .materials import Material, Subsurface
from . import shading
from .api import load_scene, render
from .errors import InputError

__version__ = "0.1.0"

__all__ = ["ATTENUATION_PRESETS", "DirectionalLight", "InputError", "Material", "PointLight", "SpotLight",
           "Subsurface", "load_scene", "render", "shading", "__version__"]
