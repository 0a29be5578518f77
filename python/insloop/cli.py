"""The ``insloop`` command line.

Each sub-command lives in ``insloop.commands.<name>`` and exposes
``register(subparsers)``; this module only wires them and turns insloop errors
into one-line messages with exit codes scripts can use:

0 success, 1 the job ran but reports a failure (e.g. a diverged run),
2 bad usage, configuration or input, 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import InsloopError

# Order shown in --help.
COMMANDS = [
    "run",
    "compare",
    "montecarlo",
    "scenarios",
    "schema",
    "replay",
    "trajectory",
    "allan",
    "calibrate",
    "import_",
    "budget",
]

EXIT_OK, EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="insloop",
        description="Accuracy of a strapdown INS inside the control loop of a UAV.",
    )
    parser.add_argument("--version", action="version", version=f"insloop {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f".commands.{name}", __package__)
        except ModuleNotFoundError as exc:  # a command not built yet
            if exc.name and exc.name.endswith(f"commands.{name}"):
                continue
            raise
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = sys.argv[1:] if argv is None else list(argv)
    if not argv or argv[0].startswith("-") and argv[0] not in ("-h", "--help", "--version"):
        # No sub-command: the main job, with any options given.
        argv = ["run", *argv]
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InsloopError as exc:
        print(f"insloop: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except FileNotFoundError as exc:
        print(f"insloop: error: file not found: {exc.filename or exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("insloop: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
