"""A batch of avatars from a list of prompts, resumable: run it, kill it, run it again.

Writes ``prompts.jsonl`` (one object per prompt, with a name and a seed) and generates one avatar
per line into ``OUT/<name>/`` with ``run_batch``, two worker processes by default. Each worker
builds Anny's model once and keeps it for every prompt it runs. ``OUT/manifest.jsonl`` records
each prompt's status, seconds and error; a second run skips what is done. Success looks like:
``done: 4, failed: 0`` and four READY avatar folders, each with ``avatar.usda`` and previews.

Run:

    python examples/batch_outfits.py out/batch [--workers 2]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

OUTFITS = {
    "runner": "A slim young man in a yellow tank top and black shorts",
    "office": "A woman in her forties wearing a white long-sleeve shirt and a grey pencil skirt",
    "weekend": "A heavy older man wearing a navy hoodie and khaki trousers",
    "summer": "A teenage girl in a floral A-line maxi dress",
}


def main() -> None:
    from tailor_warp.batch import run_batch

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    prompts = args.out / "prompts.jsonl"
    prompts.write_text("".join(json.dumps({"name": n, "prompt": p, "seed": i}) + "\n" for i, (n, p) in enumerate(OUTFITS.items())))
    result = run_batch(prompts, args.out, workers=args.workers)
    print(f"done: {len(result.done)}, failed: {len(result.failed)}")
    for name, error in result.failed.items():
        print(f"  {name}: {error}")


if __name__ == "__main__":
    main()
