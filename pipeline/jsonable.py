# SPDX-License-Identifier: GPL-3.0-or-later
"""Plain JSON values from the figures the reports and summaries hold."""

import json
import math
from pathlib import Path

import numpy as np

__all__ = ["jsonable", "to_json"]


def jsonable(value):
    """``value`` with only JSON types: dict keys become strings, tuples and
    sets lists (sets sorted), NumPy arrays and scalars Python lists and
    numbers, non-finite floats None, paths strings; anything else its repr."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, (set, frozenset)):
        return [jsonable(v) for v in sorted(value)]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return jsonable(value.item())
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, Path):
        return str(value)
    return repr(value)


def to_json(payload, indent=1):
    """JSON text of ``jsonable(payload)``."""
    return json.dumps(jsonable(payload), indent=indent)
