"""``insloop schema``: the JSON Schema of scenario files, for editors.

The schema is derived in the Rust core from the serde types that parse
scenario files (``sim::schema``), so it accepts what the core accepts:
per-axis arrays or scalars, the MATLAB-style IMU aliases, ``compensation.table``,
``[dispersion]``; unknown keys are refused (``additionalProperties: false``).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from .. import _core


def scenario_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a scenario file, as a dict."""
    return json.loads(_core.scenario_json_schema())


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("schema", help="print the JSON Schema of scenario files")
    p.set_defaults(func=main)


def main(args: argparse.Namespace) -> int:
    print(json.dumps(scenario_schema(), indent=2))
    return 0
