"""The `tailor` command's contract: help, version, and exit codes for bad input."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tailor_warp import __version__
from tailor_warp.bench.command import BENCHMARKS
from tailor_warp.cli import COMMANDS, main


def _tailor(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "tailor_warp.cli", *args], check=False, capture_output=True, text=True)


def test_version_prints_package_version():
    result = _tailor("--version")
    assert result.returncode == 0
    assert result.stdout.strip() == f"tailor-warp {__version__}"


def test_help_lists_every_stage_command():
    result = _tailor("--help")
    assert result.returncode == 0
    for name in COMMANDS:
        assert name in result.stdout


def test_unknown_command_is_bad_input_with_one_line():
    result = _tailor("no-such-stage")
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
    assert "no-such-stage" in result.stderr


def test_no_command_prints_help_and_exits_2(capsys):
    assert main([]) == 2
    assert "usage" in capsys.readouterr().out


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_command_has_help(name):
    result = _tailor(name, "--help")
    assert result.returncode == 0, result.stderr
    assert "usage" in result.stdout


HEAVY = ("warp", "torch", "pxr", "anny", "scipy", "igl")


def _heavy_modules_after(argv: list[str]) -> list[str]:
    """The heavy packages loaded by ``tailor <argv>``, run in a fresh interpreter."""
    code = (
        "import sys\nfrom tailor_warp.cli import main\n"
        f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
        f"print(sorted(m for m in {HEAVY!r} if m in sys.modules), file=sys.stderr)"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    return eval(proc.stderr.strip().splitlines()[-1])


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_command_help_loads_no_heavy_package(name):
    # --help must stay instant: a command module imports its stage inside run(), and a stage
    # package's __init__ (which loads Warp and scipy) only then.
    assert _heavy_modules_after([name, "--help"]) == []


def test_tailor_parse_loads_no_warp():
    assert _heavy_modules_after(["parse", "a tall man in a red shirt", "--json"]) == []


@pytest.mark.parametrize("name", sorted(BENCHMARKS))
def test_every_benchmark_has_help(name):
    result = _tailor("bench", name, "--help")
    assert result.returncode == 0, result.stderr
    assert "--json" in result.stdout


def test_color_options_take_a_word_or_hex_and_name_what_is_accepted():
    from tailor_warp.cli import srgb_color
    from tailor_warp.errors import TailorError

    words = {"teal": (0.0, 0.5, 0.5)}
    assert srgb_color("#FF8000", words) == (1.0, 128 / 255, 0.0)
    assert srgb_color(" Teal ", words) == (0.0, 0.5, 0.5)
    with pytest.raises(TailorError, match="#rrggbb") as bad_hex:
        srgb_color("#ff80", words, "hair colour")
    assert bad_hex.value.exit_code == 2 and "hair colour" in str(bad_hex.value)
    with pytest.raises(TailorError, match="teal"):
        srgb_color("mauve", words)
