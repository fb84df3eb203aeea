"""A slow NumPy twin of inei.textures.sampling, written from the OpenGL specification's
formulas without the compiled code's structure: wrap, nearest, bilinear, trilinear."""
from __future__ import annotations

import numpy as np


def wrap(i, n, mode):
    i = np.asarray(i)
    if mode == "repeat":
        return np.mod(i, n)
    if mode == "clamp_to_edge":
        return np.clip(i, 0, n - 1)
    m = np.mod(i, 2 * n)  # mirrored_repeat: (n − 1) − mirror((i mod 2n) − n)
    a = m - n
    return (n - 1) - np.where(a >= 0, a, -(1 + a))


def nearest(level, s, t, wrap_s="repeat", wrap_t="repeat"):
    height, width = level.shape[:2]
    i = wrap(np.floor(np.asarray(s) * width).astype(int), width, wrap_s)
    j = wrap(np.floor(np.asarray(t) * height).astype(int), height, wrap_t)
    return level[j, i]


def bilinear(level, s, t, wrap_s="repeat", wrap_t="repeat"):
    height, width = level.shape[:2]
    u, v = np.asarray(s) * width - 0.5, np.asarray(t) * height - 0.5
    i0, j0 = np.floor(u).astype(int), np.floor(v).astype(int)
    alpha, beta = (u - i0)[..., None], (v - j0)[..., None]
    i1, j1 = i0 + 1, j0 + 1
    i0, i1 = wrap(i0, width, wrap_s), wrap(i1, width, wrap_s)
    j0, j1 = wrap(j0, height, wrap_t), wrap(j1, height, wrap_t)
    return ((1 - alpha) * (1 - beta) * level[j0, i0] + alpha * (1 - beta) * level[j0, i1]
            + (1 - alpha) * beta * level[j1, i0] + alpha * beta * level[j1, i1])


def box_pyramid(level0):
    """Mip levels of a power-of-two square image by averaging 2×2 blocks."""
    levels = [np.asarray(level0, np.float64)]
    while levels[-1].shape[0] > 1:
        previous = levels[-1]
        n = previous.shape[0] // 2
        levels.append(previous.reshape(n, 2, n, 2, -1).mean(axis=(1, 3)))
    return levels


def trilinear(levels, s, t, lod):
    lod = np.clip(np.asarray(lod, np.float64), 0.0, len(levels) - 1)
    lower = np.floor(lod).astype(int)
    out = np.empty(np.shape(s) + (levels[0].shape[2],))
    for n in range(len(s)):
        d = lower[n]
        weight = lod[n] - d
        a = bilinear(levels[d], s[n:n + 1], t[n:n + 1])[0]
        b = bilinear(levels[min(d + 1, len(levels) - 1)], s[n:n + 1], t[n:n + 1])[0]
        out[n] = (1 - weight) * a + weight * b
    return out
