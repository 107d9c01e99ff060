"""95 % intervals of the grasp figures: Wilson's score interval for a rate, a seeded
percentile bootstrap over episodes for a mean (episodes are the independent units: the
targets of one episode share its scene and its earlier picks)."""

from __future__ import annotations

import math

import numpy as np

Z95 = 1.959964          # the normal quantile of a two-sided 95 % interval
BOOTSTRAP_RESAMPLES = 2000


def wilson(hits: int, n: int, z: float = Z95) -> list[float] | None:
    """Wilson's score interval ``[low, high]`` of ``hits / n`` (None when ``n`` is 0)."""
    if n <= 0:
        return None
    p = hits / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return [round(max(0.0, centre - half), 4), round(min(1.0, centre + half), 4)]


def bootstrap_mean(groups: list[list[float]], resamples: int = BOOTSTRAP_RESAMPLES,
                   seed: int = 0) -> list[float] | None:
    """The 2.5 and 97.5 percentiles of the pooled mean over ``resamples`` draws of the
    ``groups`` (one an episode) with replacement; None with fewer than two non-empty
    groups (nothing to resample)."""
    groups = [g for g in groups if g]
    if len(groups) < 2:
        return None
    sums = np.array([sum(g) for g in groups], dtype=np.float64)
    counts = np.array([len(g) for g in groups], dtype=np.float64)
    picks = np.random.default_rng(seed).integers(0, len(groups), size=(resamples, len(groups)))
    means = sums[picks].sum(axis=1) / counts[picks].sum(axis=1)
    low, high = np.percentile(means, [2.5, 97.5])
    return [round(float(low), 3), round(float(high), 3)]
