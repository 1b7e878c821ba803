"""Every script in examples/ runs to the end with tiny arguments, as Warp's test suite runs its examples.

Each script is run in a subprocess as a user would (``python examples/NAME.py ...``); the test
asserts it exits 0 and that the files its docstring promises exist. A new example needs an entry
in ``EXAMPLES`` (the first test fails until it has one).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# script -> (arguments, files it writes); "{out}" is a scratch folder of the test
EXAMPLES: dict[str, tuple[list[str], list[str]]] = {
    "fit_bodies.py": (
        ["--templates", "skirt_pencil", "--bodies", "average", "--iterations", "2", "--samples", "200", "--json", "{out}/table.json"],
        ["table.json"],
    ),
    "fit_ablation.py": (["--iterations", "2", "--samples", "200", "--json", "{out}/ablation.json"], ["ablation.json"]),
    "drape_check.py": (["{out}/drape", "--template", "skirt_pencil"], ["drape/avatar.usda", "drape/drape.usdc"]),
    "batch_outfits.py": (["{out}/batch", "--workers", "1"], ["batch/manifest.jsonl", "batch/index.html"]),
    "hair_styles.py": (["-o", "{out}/styles.png", "--strands", "300"], ["styles.png"]),
}


def test_every_example_has_tiny_arguments():
    assert sorted(p.name for p in (ROOT / "examples").glob("*.py")) == sorted(EXAMPLES)


@pytest.mark.slow
@pytest.mark.parametrize("script", sorted(EXAMPLES))
def test_example_runs(script: str, tmp_path: Path):
    arguments, outputs = EXAMPLES[script]
    command = [sys.executable, str(ROOT / "examples" / script), *(a.format(out=tmp_path) for a in arguments)]
    # from the scratch folder: a script must not depend on the checkout being the working directory
    done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=3600, check=False)
    assert done.returncode == 0, f"{script} exited {done.returncode}:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    missing = [name for name in outputs if not (tmp_path / name).is_file()]
    assert not missing, f"{script} did not write {missing}"
