"""E3 statistics: success rates per seed, mean and spread over seeds, Welch's t-test.

The spread over seeds is the population standard deviation (ddof=0) of the per-seed rates.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import stats as sstats

__all__ = ["mean_std", "welch_p"]


def mean_std(values: Sequence[float]) -> dict[str, float]:
    """``{"mean": ..., "std": ...}`` with the population std (ddof=0)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return {"mean": math.nan, "std": math.nan}
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=0))}


def welch_p(a: Sequence[float], b: Sequence[float]) -> float:
    """Two-sided Welch t-test p-value of two samples.

    When both samples are constant the test is undefined; then equal constants give 1.0 and
    different constants 0.0 (the difference is certain).
    """
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.size < 2 or y.size < 2:
        return math.nan
    if np.var(x) == 0 and np.var(y) == 0:
        return 1.0 if x.mean() == y.mean() else 0.0
    return float(sstats.ttest_ind(x, y, equal_var=False).pvalue)
