"""JSON that is valid JSON: non-finite numbers as null, numpy scalars as Python ones."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np


def strict_json(value: Any) -> Any:
    """``value`` with every non-finite float made None and numpy scalars made Python ones (JSON has no NaN)."""
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: strict_json(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict_json(v) for v in value]
    return value


def dumps(obj: Any) -> str:
    """Strict JSON text of ``obj`` (never NaN or Infinity)."""
    return json.dumps(strict_json(obj), indent=2, allow_nan=False)
