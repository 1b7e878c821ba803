"""The one progress bar of the long stages (garment relaxation, fit, drape, texture diffusion).

rich, on stderr so a command's stdout stays its result (``--json``), transient so a finished
stage leaves no bar behind, and a no-op when not asked for so callers need no branch.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator


@contextlib.contextmanager
def progress_bar(description: str, total: int, enabled: bool = True) -> Iterator[Callable[[], None]]:
    """A bar of ``total`` steps labelled ``description``; yields ``advance()``, one step a call."""
    if not enabled:
        yield lambda: None
        return
    from rich.console import Console
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeRemainingColumn

    columns = (TextColumn(description), BarColumn(), MofNCompleteColumn(), TimeRemainingColumn())
    with Progress(*columns, console=Console(stderr=True), transient=True) as bar:
        task = bar.add_task(description, total=total)
        yield lambda: bar.advance(task)
