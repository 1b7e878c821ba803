"""The errors users see.

Every error raised for bad input is a :class:`TailorError` whose message names the input, what
is wrong with it and what would be accepted. The CLI prints that message as one line and exits
with :attr:`TailorError.exit_code`; anything else escaping is a bug (exit 1).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable


class TailorError(Exception):
    """Bad input: the message says what was given, what is wrong and what is accepted."""

    exit_code = 2


class InvalidParameterError(TailorError, ValueError):
    """An unknown name, or a value out of its range."""


class InvalidMeshError(TailorError, ValueError):
    """A mesh that cannot be used or repaired."""


class OutputPathError(TailorError, OSError):
    """An output path that cannot be written."""


class InputFileError(TailorError, OSError):
    """A missing or unreadable input file."""


class CheckFailedError(TailorError):
    """A check ran and failed (for example: a garment is not simulation-ready)."""

    exit_code = 3


def unknown_name_error(kind: str, name: str, valid: Iterable[str]) -> InvalidParameterError:
    """An error for an unknown ``name`` of ``kind`` that lists the nearest valid names."""
    valid = sorted(valid)
    near = difflib.get_close_matches(name, valid, n=3, cutoff=0.5)
    hint = f"did you mean {', '.join(repr(n) for n in near)}? " if near else ""
    shown = ", ".join(valid) if len(valid) <= 24 else ", ".join(valid[:24]) + f", ... ({len(valid)} in all)"
    return InvalidParameterError(f"unknown {kind} {name!r}: {hint}valid names: {shown}")


def check_range(kind: str, name: str, value: float, low: float, high: float) -> float:
    """``value`` as a float when it lies in [low, high] (and is not NaN), else an error naming both."""
    value = float(value)
    if not (low <= value <= high):  # also rejects NaN
        raise InvalidParameterError(f"{kind} {name}={value!r} is out of range: expected a number in [{low}, {high}]")
    return value
