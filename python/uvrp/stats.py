"""Means with Student-t confidence intervals (no SciPy needed for this one quantile)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from statistics import NormalDist, fmean, stdev

from .errors import UvrpError
from .limits import finite, shown, whole


def t_quantile(p: float, dof: int) -> float:
    """Quantile of Student's t: exact for 1 and 2 degrees of freedom, otherwise the
    Cornish-Fisher expansion (error below 1e-3 from 3 degrees of freedom on, for p <= 0.995)."""
    dof_ = whole(dof)
    if dof_ is None or dof_ < 1:
        raise UvrpError(f"dof: must be a whole number of at least 1, got {shown(dof)}")
    q = finite(p)
    if q is None or not 0.0 < q < 1.0:
        raise UvrpError(f"p: must be a probability in (0, 1), got {shown(p)}")
    p, dof = q, dof_
    if dof == 1:
        return math.tan(math.pi * (p - 0.5))
    if dof == 2:
        return (2 * p - 1) / math.sqrt(2 * p * (1 - p))
    z = NormalDist().inv_cdf(p)
    v = float(dof)
    return (
        z
        + (z**3 + z) / (4 * v)
        + (5 * z**5 + 16 * z**3 + 3 * z) / (96 * v**2)
        + (3 * z**7 + 19 * z**5 + 17 * z**3 - 15 * z) / (384 * v**3)
        + (79 * z**9 + 776 * z**7 + 1482 * z**5 - 1920 * z**3 - 945 * z) / (92160 * v**4)
    )


def mean_ci(values: Sequence[float], confidence: float = 0.95) -> tuple[float, float]:
    """Mean and the half-width of its two-sided confidence interval (0 for one value)."""
    try:
        numbers = [finite(v) for v in values]
    except TypeError:
        raise UvrpError(f"values: must be a sequence of numbers, got {shown(values)}") from None
    if not numbers or None in numbers:
        raise UvrpError(f"values: must be one or more finite numbers, got {shown(values)}")
    level = finite(confidence)
    if level is None or not 0.0 < level < 1.0:
        raise UvrpError(f"confidence: must be in (0, 1), got {shown(confidence)}")
    values, confidence = numbers, level
    mean = fmean(values)
    if len(values) < 2:
        return mean, 0.0
    half = t_quantile(0.5 + confidence / 2, len(values) - 1) * stdev(values) / math.sqrt(len(values))
    return mean, half
