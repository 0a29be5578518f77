"""``insloop schema``: a JSON Schema of scenario files, for editors.

Derived from the fully resolved built-in thesis scenario: every key the
schema (the Rust serde structs) knows, with its type and default, and
``additionalProperties: false`` as the core rejects unknown keys. Enumerated
string keys list their allowed values.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..sim import load_scenario

ENUMS = {
    ("ins", "algorithm"): ["increments", "seed"],
    ("ins", "vertical"): ["inertial", "fixed"],
    ("navigation", "source"): ["sins", "truth"],
    ("compensation", "source"): ["chamber", "truth", "table"],
    ("compensation", "calibration"): ["unit", "type"],
    ("flight", "earth"): ["krasovsky", "wgs84", "pz90"],
    ("flight", "turbulence", "severity"): ["none", "light", "moderate", "severe"],
}
OPTIONAL_SECTIONS = {
    "dispersion",
    "flight",
    "imu",
    "thermal",
    "compensation",
    "ins",
    "navigation",
    "rates",
    "name",
    "description",
    "seed",
}


def _schema(value: Any, path: tuple[str, ...]) -> dict[str, Any]:
    if isinstance(value, bool):
        s: dict[str, Any] = {"type": "boolean"}
    elif isinstance(value, int):
        s = {"type": "integer"}
    elif isinstance(value, float):
        s = {"type": "number"}
    elif isinstance(value, str):
        s = {"type": "string"}
        if path in ENUMS:
            s["enum"] = ENUMS[path]
    elif isinstance(value, list):
        s = {"type": "array"}
        if value:
            s["items"] = _schema(value[0], (*path, "[]"))
        return s
    elif isinstance(value, dict):
        return {
            "type": "object",
            "additionalProperties": False,
            "properties": {k: _schema(v, (*path, k)) for k, v in value.items()},
        }
    else:
        return {}
    s["default"] = value
    return s


def scenario_schema() -> dict[str, Any]:
    resolved = load_scenario("thesis-no-tc").resolved
    s = _schema(resolved, ())
    s["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    s["title"] = "insloop scenario"
    s["required"] = [k for k in resolved if k not in OPTIONAL_SECTIONS]
    imu = s["properties"]["imu"]["properties"]["preset"]
    imu["enum"] = ["ideal", "thesis", "consumer", "industrial", "tactical", "navigation"]
    s["properties"]["thermal"]["properties"]["preset"] = {
        "type": "string",
        "enum": ["none", "thesis"],
    }
    num = {"oneOf": [{"type": "number"}, {"type": "array", "items": {"type": "number"}}]}
    s["properties"]["dispersion"] = {
        "type": "object",
        "description": "per-run dispersions: key path -> {sigma} (normal about the nominal) "
        "or {low, high} (uniform)",
        "additionalProperties": {
            "type": "object",
            "additionalProperties": False,
            "properties": {"sigma": num, "low": num, "high": num},
        },
    }
    return s


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schema", help="print a JSON Schema of scenario files")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    print(json.dumps(scenario_schema(), indent=2))
    return 0
