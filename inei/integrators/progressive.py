"""Progressive rendering over tiles: sample budgets, time budgets, progress and Ctrl-C.

An integrator supplies a compiled kernel that adds ``count`` samples (sample indices
``start`` … ``start + count − 1``) of every pixel of some tiles into an accumulation
buffer. This driver renders passes over the whole image, sized so that a pass takes
about :data:`PASS_SECONDS`, each split into kernel calls of about :data:`CALL_SAMPLES`
samples so that Ctrl-C is noticed quickly. Every sample draws its random numbers from
its own stream (seed, pixel, sample index), so an image depends only on the seed and the
samples per pixel, not on passes, tiles or threads.

Memory: one float64 (H, W, 3) accumulator plus float32 (H, W, C) term buffers when asked,
turned into means in place at the end; 3840×2160 needs 0.2 GB for the accumulator, 0.1 GB
for the float32 image and 0.7 GB more with the path tracer's 21 term channels. Adaptive
sampling (:meth:`Progressive.run_adaptive`) adds the pilot's (H, W, 2) float64 statistics
(0.13 GB at 3840×2160, freed once the samples are shared out) and two (H, W) int64 counts
(0.07 GB each).
"""
from __future__ import annotations

import math
import time
from typing import Callable, Optional

import numpy as np

from .. import interrupts
from ..limits import finite_image
from .adaptive import pilot_samples, sample_allocation, sample_spread

TILE_SIZE = 16
PASS_SECONDS = 0.5
CALL_SAMPLES = 1 << 19
MAX_PASS_GROWTH = 8


def tiles_of(width: int, height: int, tile_size: int = TILE_SIZE) -> np.ndarray:
    """(N, 4) int64 tiles (x0, y0, x1, y1) covering the image in row-major order."""
    rows = []
    for y0 in range(0, height, tile_size):
        for x0 in range(0, width, tile_size):
            rows.append((x0, y0, min(x0 + tile_size, width), min(y0 + tile_size, height)))
    return np.asarray(rows, dtype=np.int64).reshape(-1, 4)


class Progressive:
    """Accumulates samples of a tile kernel until a sample or time budget is met.

    Parameters
    ----------
    kernel : callable
        ``kernel(tiles, start, count, accumulator, terms)`` adds samples ``start`` …
        ``start + count − 1`` of each pixel of ``tiles`` into ``accumulator`` (H, W, 3)
        float64 and ``terms`` (H, W, C) float32.
    width, height : int
    term_channels : int
        C, the number of float32 term channels (0: none).
    """

    def __init__(self, kernel: Callable, width: int, height: int, term_channels: int = 0):
        self.kernel = kernel
        self.width, self.height = width, height
        self.tiles = tiles_of(width, height)
        self.accumulator = np.zeros((height, width, 3), np.float64)
        self.terms = np.zeros((height, width, term_channels) if term_channels else (1, 1, 1), np.float32)
        self.tile_samples = np.zeros(len(self.tiles), np.int64)
        self.pixel_samples = None      # (H, W) int64 after adaptive sampling (then tile_samples is not used)

    def _pass(self, start: int, count: int, statistics: Optional[np.ndarray] = None) -> None:
        pixels_per_tile = max(1, int(np.mean((self.tiles[:, 2] - self.tiles[:, 0]) * (self.tiles[:, 3] - self.tiles[:, 1]))))
        tiles_per_call = max(1, CALL_SAMPLES // (pixels_per_tile * count))
        wanted = () if statistics is None else (statistics,)
        for first in range(0, len(self.tiles), tiles_per_call):
            chunk = self.tiles[first:first + tiles_per_call]
            self.kernel(chunk, start, count, self.accumulator, self.terms, *wanted)
            self.tile_samples[first:first + len(chunk)] += count

    def _tile_sums(self, values: np.ndarray) -> np.ndarray:
        """The total of an (H, W) array over each tile."""
        return np.array([values[y0:y1, x0:x1].sum() for x0, y0, x1, y1 in self.tiles])

    @staticmethod
    def _calls(order: np.ndarray, samples: np.ndarray) -> list[np.ndarray]:
        """``order`` (tile indices) cut into runs of about CALL_SAMPLES samples each (at least one tile)."""
        calls, start, total = [], 0, 0
        for k, tile in enumerate(order):
            if k > start and total + samples[tile] > CALL_SAMPLES:
                calls.append(order[start:k])
                start, total = k, 0
            total += samples[tile]
        return calls + [order[start:]] if start < len(order) else calls

    def run_adaptive(self, spp: int, progress: Optional[Callable[[int, Optional[int]], None]] = None) -> bool:
        """Render spp · W · H samples shared out by each pixel's noise (:mod:`.adaptive`); True if interrupted.

        The pilot is one pass, and the rest one more, each split into calls of about
        CALL_SAMPLES samples; ``progress`` hears the mean samples per pixel after each call.
        """
        pilot = pilot_samples(spp)
        try:
            statistics = np.zeros((self.height, self.width, 2))
            self._pass(0, pilot, statistics)
            self.pixel_samples = np.full((self.height, self.width), pilot, np.int64)
            if progress is not None:
                progress(pilot, spp)
            if interrupts.requested():
                return True
            spread, cost = sample_spread(self.accumulator, statistics[..., 0], pilot), statistics[..., 1] / pilot
            extra = sample_allocation(spread, cost, pilot, spp)
            del statistics
            # The dearest tiles first, so that the cheap ones fill the threads' last moments
            order = np.argsort(-self._tile_sums(extra * np.maximum(cost, 1.0)), kind="stable")
            flat, pixels = extra.reshape(-1), self.width * self.height
            for chunk in self._calls(order, self._tile_sums(extra)):
                self.kernel(self.tiles[chunk], pilot, flat, self.accumulator, self.terms)
                for x0, y0, x1, y1 in self.tiles[chunk]:
                    self.pixel_samples[y0:y1, x0:x1] += extra[y0:y1, x0:x1]
                if progress is not None:
                    progress(int(self.pixel_samples.sum() // pixels), spp)
                if interrupts.requested():
                    return True
        except KeyboardInterrupt:
            return True
        return False

    def run(self, spp: Optional[int], time_budget: Optional[float] = None,
            progress: Optional[Callable[[int, Optional[int]], None]] = None, first_sample: int = 0) -> bool:
        """Render until ``spp`` samples per pixel or ``time_budget`` seconds; True if interrupted.

        With only a time budget, passes continue until the budget is spent (at least one
        sample per pixel is always taken). The samples taken are ``first_sample``,
        ``first_sample + 1`` …: renders of disjoint sample ranges add up to one render of
        their union (how a path trace is split across machines).
        """
        if spp is None and time_budget is None:
            raise ValueError("give spp, time_budget or both")
        started = time.perf_counter()
        done = 0
        pass_count = 1
        seconds_per_sample = None
        try:
            while spp is None or done < spp:
                if seconds_per_sample is not None:
                    pass_count = max(1, min(int(PASS_SECONDS / max(seconds_per_sample, 1e-9)),
                                            pass_count * MAX_PASS_GROWTH))
                if spp is not None:
                    pass_count = min(pass_count, spp - done)
                if time_budget is not None and done > 0:
                    remaining = time_budget - (time.perf_counter() - started)
                    if seconds_per_sample is not None:
                        pass_count = min(pass_count, int(remaining / max(seconds_per_sample, 1e-9)))
                    if remaining <= 0 or pass_count < 1:
                        break
                pass_started = time.perf_counter()
                self._pass(first_sample + done, pass_count)
                done += pass_count
                elapsed = time.perf_counter() - pass_started
                seconds_per_sample = elapsed / pass_count
                if progress is not None:
                    progress(done, spp)
                if interrupts.requested():   # a Ctrl-C that a C callback swallowed
                    return True
        except KeyboardInterrupt:
            return True
        return False

    @property
    def samples_per_pixel(self) -> int:
        """Samples every pixel has received (after adaptive sampling: their mean, rounded down)."""
        if self.pixel_samples is not None:
            return int(self.pixel_samples.sum() // self.pixel_samples.size)
        return int(self.tile_samples.min()) if len(self.tile_samples) else 0

    def _normalise(self) -> None:
        """Divide the sums by each tile's sample count, in place (once): no second image in memory."""
        if getattr(self, "_normalised", False):
            return
        self._normalised = True
        if self.pixel_samples is not None:
            scale = np.where(self.pixel_samples > 0, 1.0 / np.maximum(self.pixel_samples, 1), 0.0)
            self.accumulator *= scale[..., None]
            if self.terms.shape[:2] == self.accumulator.shape[:2]:
                self.terms *= scale.astype(np.float32)[..., None]
            return
        for (x0, y0, x1, y1), n in zip(self.tiles, self.tile_samples):
            scale = 1.0 / n if n > 0 else 0.0
            self.accumulator[y0:y1, x0:x1] *= scale
            if self.terms.shape[:2] == self.accumulator.shape[:2]:
                self.terms[y0:y1, x0:x1] *= np.float32(scale)

    def image(self) -> np.ndarray:
        """The mean of the samples so far, (H, W, 3) float32 (tiles without samples are 0).

        Ends the render: the sums are turned into means in place.
        """
        self._normalise()
        return finite_image(self.accumulator).astype(np.float32)   # within float32, before the cast

    def term(self, first: int, channels: int) -> np.ndarray:
        """Mean of term channels ``first`` … ``first + channels − 1``, (H, W[, channels]) float32.

        A view into the term buffer (the buffers of one render share its memory).
        """
        self._normalise()
        block = self.terms[..., first:first + channels]
        return block[..., 0] if channels == 1 else block


def resolve_budget(settings_spp: int, spp: Optional[int], time_budget: Optional[float]) -> tuple[Optional[int], Optional[float]]:
    """The (spp, time budget) to render with: explicit values win; with neither, the scene's spp."""
    if time_budget is not None and (not math.isfinite(time_budget) or time_budget <= 0):
        raise ValueError(f"time_budget must be a positive number of seconds, got {time_budget!r}")
    if spp is not None and spp < 1:
        raise ValueError(f"spp must be >= 1, got {spp!r}")
    if spp is None and time_budget is None:
        spp = settings_spp
    return spp, time_budget
