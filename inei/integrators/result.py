"""What every integrator returns: the linear image, its term buffers, and how far it got."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..limits import finite_image


@dataclass
class IntegratorResult:
    """The output of one integrator run.

    Attributes
    ----------
    image : (H, W, 3) float32
        Linear RGB radiance (path tracer: W/(m² sr)), row 0 at the top.
    aovs : dict of str to (H, W) or (H, W, 3) float32
        Term buffers; each integrator documents its names.
    spp : int
        Samples per pixel every pixel received.
    interrupted : bool
        True when Ctrl-C (KeyboardInterrupt) stopped a progressive render early;
        ``image`` then holds what was accumulated until then.

    The image is the last place a non-finite value could hide: it is passed through
    :func:`inei.limits.finite_image` (NaN → 0, clamped to ±``MAX_PIXEL_VALUE``).
    """

    image: np.ndarray
    aovs: dict = field(default_factory=dict)
    spp: int = 0
    interrupted: bool = False

    def __post_init__(self):
        image = np.asarray(self.image)
        self.image = finite_image(image if image.flags.writeable else image.copy())
