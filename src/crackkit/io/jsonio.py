"""JSON for run files and command output: numpy arrays and scalars as lists and numbers, NaN as null."""
from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

__all__ = ["jsonable", "dump_json"]


def jsonable(x: Any) -> Any:
    """``x`` with numpy arrays and scalars turned into lists and numbers, non-finite floats into ``None``."""
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return jsonable(x.item())
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def dump_json(obj: Any) -> str:
    """``obj`` as indented JSON (see :func:`jsonable`)."""
    return json.dumps(jsonable(obj), indent=2)
