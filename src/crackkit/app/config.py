"""Run configuration: TOML files and ``--set key=value`` pairs, validated before any work."""
from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

from ..errors import ParameterError, did_you_mean

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: Top-level keys a config file may hold, with what they mean.
CONFIG_KEYS = {
    "problem": "problem name",
    "parameters": "table of problem parameters",
    "criterion": "driving criterion name",
    "criteria": "list of criteria evaluated for the record",
    "criterion_parameters": "table of criterion parameters (Gc, K_Ic, r_c, ...)",
    "da": "crack increment (length, or fraction of the specimen size with da_relative)",
    "da_relative": "true: da is a fraction of the specimen size",
    "adaptive": "true: smaller increments where the path turns",
    "corrector": "true: predictor-corrector kink (re-evaluated at the mid-step)",
    "kink_control": "cohesive insertion: criterion (lay the criterion's kink) or secant (the root of the secant "
                    "on local symmetry through the tip's last two onsets)",
    "steps": "maximum number of growth steps",
    "max_length": "maximum crack length",
    "out": "output folder",
    "overwrite": "true: reuse a non-empty out folder, removing the files crackkit wrote there first",
    "solver": "linear solver back-end (auto, superlu, pardiso)",
    "sif_method": "interaction or dcm",
    "sif_radius": "domain radius of the interaction integral",
    "fields": "true: write VTU field files per step",
    "workers": "number of processes for compare and sweep",
    "vary": "table {parameter = [values...]} of a sweep",
}


def parse_set(pairs: list[str] | None) -> dict[str, str]:
    """``["a=0.3", "plane=stress"]`` -> ``{"a": "0.3", "plane": "stress"}``."""
    out: dict[str, str] = {}
    for item in pairs or []:
        if "=" not in item:
            raise ParameterError("--set", item, "key=value")
        k, v = item.split("=", 1)
        k = k.strip()
        if not k:
            raise ParameterError("--set", item, "key=value with a non-empty key")
        out[k] = v.strip()
    return out


def load_config(path: str | Path | None) -> dict[str, Any]:
    """Read and check a TOML config; unknown keys fail naming the key."""
    if path is None:
        return {}
    p = Path(path)
    if not p.is_file():
        raise ParameterError("--config", str(path), "an existing TOML file")
    try:
        data = tomllib.loads(p.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError("--config", str(path), f"valid TOML ({exc})") from None
    for key in data:
        if key not in CONFIG_KEYS:
            raise ParameterError(key, data[key], did_you_mean(key, CONFIG_KEYS) + "a config key, one of "
                                 + ", ".join(CONFIG_KEYS))
    for table in ("parameters", "criterion_parameters"):
        if table in data and not isinstance(data[table], dict):
            raise ParameterError(table, data[table], "a TOML table")
    return data
