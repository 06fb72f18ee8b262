"""Seeded random sub-streams and the stochastic processes the error models use.

Every error component draws from its own generator, keyed by a stable name, so
changing one sensor's parameters (or how many numbers it draws) never reshuffles
another's: ``streams(seed)("dvl.noise")`` is ``np.random.default_rng`` over a
``SeedSequence`` of the seed and the name's CRC-32.
"""

from __future__ import annotations

import zlib
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
Streams = Callable[[str], np.random.Generator]


def streams(seed: int) -> Streams:
    """A factory of named, independent generators for ``seed``."""
    def stream(name: str) -> np.random.Generator:
        return np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(name.encode())]))
    return stream


def gauss_markov(rng: np.random.Generator, t: F64, sigma: float, tau_s: float,
                 dims: int = 1, step_s: float = 1.0) -> F64:
    """A stationary first-order Gauss-Markov process sampled at times ``t``.

    The process runs on a coarse grid of ``step_s`` (it is slow by construction)
    and is linearly interpolated onto ``t``; the first value is drawn from the
    stationary distribution, so ``sigma`` is the process's standard deviation.

    Returns:
        Array of shape ``(len(t), dims)``.
    """
    n = max(2, int(np.ceil((t[-1] - t[0]) / step_s)) + 2) if len(t) else 2
    grid = t[0] + step_s * np.arange(n) if len(t) else np.arange(n, dtype=float)
    a = float(np.exp(-step_s / tau_s)) if tau_s > 0 else 0.0
    w = rng.standard_normal((n, dims)) * sigma
    x = np.empty((n, dims))
    x[0] = w[0]
    q = np.sqrt(1.0 - a * a)
    for k in range(1, n):  # n ~ duration / step_s: a few thousand steps
        x[k] = a * x[k - 1] + q * w[k]
    if not len(t):
        return np.empty((0, dims))
    return np.stack([np.interp(t, grid, x[:, d]) for d in range(dims)], axis=1)


def random_walk(rng: np.random.Generator, t: F64, sigma_per_sqrt_s: float,
                step_s: float = 1.0) -> F64:
    """A random walk starting at 0, ``sigma_per_sqrt_s`` growth, sampled at ``t``."""
    if not len(t):
        return np.empty(0)
    n = max(2, int(np.ceil((t[-1] - t[0]) / step_s)) + 2)
    grid = t[0] + step_s * np.arange(n)
    steps = rng.standard_normal(n) * sigma_per_sqrt_s * np.sqrt(step_s)
    steps[0] = 0.0
    return np.interp(t, grid, np.cumsum(steps))


def smooth_knots(rng: np.random.Generator, x: F64, sigma: float, spacing: float) -> F64:
    """Smooth random function of ``x``: N(0, sigma) knots every ``spacing``, interpolated."""
    if not len(x):
        return np.empty(0)
    n = max(2, int(np.ceil((x[-1] - x[0]) / spacing)) + 2)
    grid = x[0] + spacing * np.arange(n)
    return np.interp(x, grid, rng.standard_normal(n) * sigma)


def moving_average(y: F64, window: int) -> F64:
    """Centred moving average with edge values held (window in samples, >= 1)."""
    if window <= 1 or len(y) < 2:
        return y.copy()
    half = window // 2
    padded = np.concatenate([np.full(half, y[0]), y, np.full(half, y[-1])])
    c = np.cumsum(np.concatenate([[0.0], padded]))
    w = 2 * half + 1
    return (c[w:] - c[:-w]) / w
