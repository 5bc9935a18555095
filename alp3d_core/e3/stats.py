"""E3 statistics, computed by scipy: mean and spread over seeds, 95% intervals of a success
rate, Welch's t-test between two variants.

* The spread over seeds is the population standard deviation (ddof=0) of the per-seed rates.
* The 95% interval of a success rate is Wilson's score interval over every step attempt it
  pools (``scipy.stats.binomtest``); it is defined at 0 and 1 too, where a t-interval over three
  seeds is not.
* Welch's test is ``scipy.stats.ttest_ind(equal_var=False)``. With both samples constant its
  statistic is 0/0: the p-value is then not defined, and says why, instead of a number.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy import stats as sstats

__all__ = ["Welch", "mean_std", "welch", "wilson_interval"]


def mean_std(values: Sequence[float]) -> dict[str, float]:
    """``{"mean": ..., "std": ...}`` with the population std (ddof=0)."""
    arr = np.asarray(values, dtype=np.float64)
    if arr.size == 0:
        return {"mean": math.nan, "std": math.nan}
    return {"mean": float(arr.mean()), "std": float(arr.std(ddof=0))}


def wilson_interval(successes: int, trials: int) -> tuple[float, float] | None:
    """The 95% Wilson score interval of ``successes`` in ``trials``; None without trials."""
    if trials <= 0:
        return None
    ci = sstats.binomtest(int(successes), int(trials)).proportion_ci(0.95, method="wilson")
    return float(ci.low), float(ci.high)


@dataclass(frozen=True, slots=True)
class Welch:
    """A two-sided Welch t-test: the p-value, or None and the reason it is not defined."""

    p: float | None
    reason: str | None = None

    def text(self) -> str:
        """The p-value for a table: ``0.013``, or ``n/a`` with its reason."""
        return f"{self.p:.2g}" if self.p is not None else f"n/a ({self.reason})"


def welch(a: Sequence[float], b: Sequence[float]) -> Welch:
    """Two-sided Welch t-test of two samples."""
    x, y = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    if x.size < 2 or y.size < 2:
        return Welch(None, "fewer than two values in a sample")
    if np.var(x) == 0 and np.var(y) == 0:
        same = "equal" if x.mean() == y.mean() else "different"
        return Welch(None, f"both samples constant ({same} values)")
    with warnings.catch_warnings():  # scipy warns about a constant sample; that case is exact
        warnings.simplefilter("ignore", RuntimeWarning)
        return Welch(float(sstats.ttest_ind(x, y, equal_var=False).pvalue))
