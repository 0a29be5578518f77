"""The insloop exception tree.

``InsloopError`` is the base; ``ConfigError`` (bad scenario or option) and
``InputError`` (malformed data file or array) are also ``ValueError``.
The Rust core raises these classes directly.

A run or replay whose solution leaves its domain is not an exception: it is a
result whose status says ``"diverged"`` with the time and reason (the record
up to that point is kept), like a ground impact.
"""

from __future__ import annotations


class InsloopError(Exception):
    """Base class of every error insloop raises on purpose."""


class ConfigError(InsloopError, ValueError):
    """A configuration key is missing, misspelt, of the wrong type or out of range."""


class InputError(InsloopError, ValueError):
    """An input file or array is malformed; the message names the row/column."""
