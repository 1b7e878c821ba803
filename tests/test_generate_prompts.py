"""Issue 8's acceptance: the default prompt and five varied ones give READY, valid avatars.

Default settings throughout, so this takes minutes (`make test-slow`); `tests/test_pipeline.py`
covers the pipeline's mechanics quickly.
"""

from __future__ import annotations

import pytest

from tailor_warp.pipeline import DEFAULT_PROMPT, GenerateSettings, generate
from tailor_warp.usd.stage import validation_errors

PROMPTS = [
    DEFAULT_PROMPT,
    "An elderly man with a grey beard in a navy hoodie and khaki shorts",
    "A tall athletic woman wearing a black sheath dress",
    "A ten-year-old boy in a green long-sleeve shirt and denim trousers",
    "A heavy middle-aged woman wearing a floral A-line maxi dress",
    "A short young woman in a yellow tank top and a circle skirt",
]


@pytest.mark.slow
@pytest.mark.parametrize("prompt", PROMPTS)
def test_prompt_gives_a_ready_avatar_that_validates(prompt, tmp_path):
    summary = generate(prompt, tmp_path / "avatar", settings=GenerateSettings(cache_dir=str(tmp_path / "cache"), progress=False))
    assert validation_errors(tmp_path / "avatar" / "avatar.usda") == []
    assert summary["ready"], summary["simcheck"]["failures"]
