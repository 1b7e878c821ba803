"""Functions that spawned processes import by name in the cache and batch tests (so they pickle).

Jobs append one line per finished run to ``$TAILOR_TEST_COUNTS/<job folder name>.log``, a record
kept outside the manifest, so a test can count how often each prompt really ran.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from tailor_warp.cache import cached_stage

_INITIALIZED: list[int] = []


def slow_job(prompt: str, out_dir: Path, seed: int) -> dict:
    """Sleep ``$TAILOR_TEST_JOB_SECONDS`` (default 1), fail if the prompt says so, else write and count."""
    time.sleep(float(os.environ.get("TAILOR_TEST_JOB_SECONDS", "1.0")))
    if "fail" in prompt:
        raise ValueError(f"prompt {prompt!r} asked to fail")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    (out_dir / "result.json").write_text(json.dumps({"prompt": prompt, "seed": seed}))
    _count(out_dir.name)
    return {"words": len(prompt.split()), "pid": os.getpid(), "initialized": list(_INITIALIZED)}


def crashing_job(prompt: str, out_dir: Path, seed: int) -> dict:
    """``slow_job``, except that a prompt saying "crash" kills its worker process outright."""
    if "crash" in prompt:
        os._exit(17)
    return slow_job(prompt, out_dir, seed)


def mark_initialized() -> None:
    """A worker initializer: records that it ran in this process."""
    _INITIALIZED.append(os.getpid())


def _count(name: str) -> None:
    counts = Path(os.environ["TAILOR_TEST_COUNTS"])
    counts.mkdir(parents=True, exist_ok=True)
    with open(counts / f"{name}.log", "a") as log:
        log.write(f"{os.getpid()}\n")


def compute_slowly(cache_dir: str, markers: str, barrier, seconds: float) -> tuple[str, bool]:
    """Run ``cached_stage`` on one fixed key with a compute that writes two files ``seconds`` apart."""

    def compute(folder: Path) -> None:
        Path(markers, f"{os.getpid()}").write_text("computed")
        (folder / "a.txt").write_text(str(os.getpid()))
        time.sleep(seconds)
        (folder / "b.txt").write_text(str(os.getpid()))

    if barrier is not None:
        barrier.wait()
    path, hit = cached_stage(cache_dir, "body", {"spec": "same"}, compute)
    return str(path), hit
