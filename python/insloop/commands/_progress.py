"""Progress display for the commands: bars on stderr, only when stdout is a
terminal (pipes, files and ``--json`` get none)."""

from __future__ import annotations

import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

from tqdm import tqdm

# A job shorter than this shows nothing (s).
DELAY_S = 2.0


def enabled(quiet: bool = False) -> bool:
    return not quiet and sys.stdout.isatty()


def bar(total: int, desc: str, unit: str, on: bool) -> tqdm:
    """A counting bar (runs, batches) on stderr."""
    return tqdm(total=total, desc=desc, unit=unit, disable=not on, file=sys.stderr, delay=DELAY_S)


@contextmanager
def busy(desc: str, on: bool) -> Iterator[None]:
    """While a single long call runs in the core (it reports no fraction),
    show the elapsed time after DELAY_S, refreshed by a daemon thread."""
    if not on:
        yield
        return
    stop = threading.Event()

    def show() -> None:
        if stop.wait(DELAY_S):
            return
        with tqdm(
            desc=desc, bar_format="{desc}: {elapsed} elapsed", file=sys.stderr, leave=False
        ) as t:
            while not stop.wait(0.5):
                t.refresh()

    th = threading.Thread(target=show, daemon=True)
    th.start()
    try:
        yield
    finally:
        stop.set()
        th.join(timeout=1.0)
