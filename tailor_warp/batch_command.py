"""``tailor batch PROMPTS -o OUT``: generate one avatar per prompt, resumable after an interruption."""

from __future__ import annotations

import argparse
from pathlib import Path

from tailor_warp.batch import DEFAULT_JOB


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "prompts",
        type=Path,
        help="prompts.txt (one prompt per line; blank and '#' lines skipped) or prompts.jsonl "
        '(one object per line: {"prompt": ..., "name": optional folder name, "seed": optional})',
    )
    parser.add_argument("-o", "--out", type=Path, required=True, help="output folder: one sub-folder per prompt, plus manifest.jsonl")
    parser.add_argument("--workers", type=int, default=1, help="jobs run at once, each in its own process (default 1)")
    parser.add_argument("--seed", type=int, default=0, help="base seed: prompt i without its own seed uses SEED + i (default 0)")
    parser.add_argument(
        "--retry-failed", action="store_true", help="run prompts that failed before again (by default only interrupted ones rerun)"
    )
    parser.add_argument("--no-resume", action="store_true", help="ignore the manifest and run every prompt again")
    parser.add_argument("--job", default=DEFAULT_JOB, help=f"the function run per prompt, as module:function (default {DEFAULT_JOB})")


def run(args: argparse.Namespace) -> int:
    """Exit 0 when every prompt is done, 3 when some failed (the manifest says why)."""
    import sys

    from tailor_warp.batch import MANIFEST, run_batch

    result = run_batch(
        args.prompts,
        args.out,
        workers=args.workers,
        job=args.job,
        seed=args.seed,
        resume=not args.no_resume,
        retry_failed=args.retry_failed,
    )
    total = len(result.done) + len(result.failed)
    print(f"{len(result.done)}/{total} done, {len(result.failed)} failed, {len(result.ran)} run now; see {args.out / MANIFEST}")
    for name, error in result.failed.items():
        print(f"failed {name}: {error}", file=sys.stderr)
    return 3 if result.failed else 0
