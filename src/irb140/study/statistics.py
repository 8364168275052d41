"""What a Monte Carlo study says: success rate, percentiles and the worst samples."""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np


def percentiles(values: Sequence[float]) -> dict:
    """``{"p50", "p95", "max", "min", "count"}`` of the finite values (None when there are none).

    Percentiles by linear interpolation between order statistics (numpy's default).
    """
    finite = np.array([v for v in values if v is not None and math.isfinite(v)], dtype=float)
    if not finite.size:
        return {"p50": None, "p95": None, "max": None, "min": None, "count": 0}
    return {
        "p50": float(np.percentile(finite, 50)),
        "p95": float(np.percentile(finite, 95)),
        "max": float(finite.max()),
        "min": float(finite.min()),
        "count": int(finite.size),
    }


def success_rate(completed: Sequence[bool]) -> float | None:
    """Fraction of the runs that completed (None for no runs)."""
    return sum(bool(c) for c in completed) / len(completed) if len(completed) else None


def worst(rows: Sequence[dict], key: str, count: int = 5) -> list[dict]:
    """The rows that failed first (by index), then the largest ``key``; at most ``count``."""

    def rank(row):
        value = row.get(key)
        bad = value is None or not math.isfinite(value)
        return (row.get("completed", False), -(value if not bad else math.inf), row.get("sample", 0))

    return sorted(rows, key=rank)[:count]
