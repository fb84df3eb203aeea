"""inei (陰影, "shading"): the classic illumination model, exactly, and a path tracer.

The public names are imported on first use (PEP 562), so ``import inei`` and the start of
the ``inei`` command stay cheap: numba and the kernels load when a name first needs them,
and a Ctrl-C during that start-up reaches the CLI's handler instead of the interpreter's.
"""
import os as _os

# numba's OpenMP workers otherwise spin while they wait, taking a busy machine's cores from
# the main thread (the effect is in docs/performance.md). A caller's setting wins.
_os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

from .errors import InputError, use_one_line_warnings  # noqa: E402  (light: no numba)

use_one_line_warnings()

__version__ = "0.1.0"

# Each public name and the module that defines it.
_LAZY_NAMES = {
    "ATTENUATION_PRESETS": "lights", "DirectionalLight": "lights", "PointLight": "lights", "SpotLight": "lights",
    "RectLight": "lights", "DiskLight": "lights", "SphereLight": "lights", "UniformSky": "lights",
    "GradientSky": "lights", "SunLight": "lights", "EnvironmentMap": "lights",
    "Material": "materials", "Subsurface": "materials", "shading": None,
    "Scene": "compose", "Camera": "compose", "Sphere": "compose", "Plane": "compose", "Box": "compose",
    "Teapot": "compose", "Mesh": "compose", "load_dict": "compose",
    "load_scene": "api", "render": "api", "quick_look_scene": "api",
}

__all__ = ["ATTENUATION_PRESETS", "Box", "Camera", "DirectionalLight", "DiskLight", "EnvironmentMap", "GradientSky",
           "InputError", "Material", "Mesh", "Plane", "PointLight", "RectLight", "Scene", "Sphere", "SphereLight",
           "SpotLight", "Subsurface", "SunLight", "Teapot", "UniformSky", "load_dict", "load_scene",
           "quick_look_scene", "render", "shading", "__version__"]


def __getattr__(name):
    """Import a public name's module on first use."""
    if name not in _LAZY_NAMES:
        raise AttributeError(f"module 'inei' has no attribute {name!r}")
    from importlib import import_module

    from . import _numba_cache  # noqa: F401  (kernel cache stamps cover the whole package: before any @njit)

    module = import_module(f".{_LAZY_NAMES[name] or name}", __name__)
    value = module if _LAZY_NAMES[name] is None else getattr(module, name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY_NAMES))
