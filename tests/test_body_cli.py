"""``tailor body`` through the real CLI entry point: success, and bad input as exit 2 with one line."""

from __future__ import annotations

import pytest

from tailor_warp.cli import main
from tailor_warp.usd.stage import validation_errors


def _run(capsys, *argv):
    code = main(["body", *argv])
    captured = capsys.readouterr()
    return code, [line for line in captured.err.splitlines() if line.strip()]


def test_body_command_writes_the_avatar(tmp_path, capsys):
    out = tmp_path / "out" / "avatar.usda"
    code, _ = _run(capsys, "--param", "gender=0.2", "--param", "weight=0.6", "--age", "35", "--height-cm", "172", "-o", str(out))
    assert code == 0
    assert sorted(p.relative_to(out.parent).as_posix() for p in out.parent.rglob("*") if p.is_file()) == [
        "avatar.usda", "body.usdc", "textures/body_albedo.jpg",
    ]
    assert validation_errors(out) == []
    from tailor_warp.body import read_body

    body = read_body(out)
    assert abs(body.measurements["height"] - 1.72) < 0.02
    assert body.phenotypes["gender"] == 0.2 and body.spec.age_years == 35


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--param", "gendr=0.2"], "did you mean 'gender'"),
        (["--param", "weight=1.5"], r"weight=1.5 is out of range: expected a number in \[0.0, 1.0\]"),
        (["--param", "weight=heavy"], "is not a number"),
        (["--local", "buttocks-volume-inc=0.5"], "did you mean 'buttocks-volume-incr'"),
        (["--local", "buttocks-volume-incr=-2"], r"out of range: expected a number in \[-1.0, 1.0\]"),
        (["--age", "6", "--height-cm", "185"], r"expected a height in \["),
    ],
)
def test_bad_parameters_exit_2_with_one_line_and_no_file(tmp_path, capsys, argv, message):
    import re

    out = tmp_path / "avatar.usda"
    code, err = _run(capsys, *argv, "-o", str(out))
    assert code == 2
    assert len(err) == 1 and re.search(message, err[0]), err
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_exits_2_and_writes_nothing(tmp_path, capsys):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a folder")
    code, err = _run(capsys, "-o", str(blocker / "out" / "avatar.usda"))
    assert code == 2 and len(err) == 1 and "cannot be created" in err[0]
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["a_file"]


def test_output_must_be_usda_or_a_folder(tmp_path, capsys):
    code, err = _run(capsys, "-o", str(tmp_path / "avatar.usdc"))
    assert code == 2 and len(err) == 1 and ".usda" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_out_is_the_spelling_and_the_old_output_still_parses():
    from tailor_warp.cli import build_parser

    for flag in ("-o", "--out", "--output"):
        argv = ["body", flag, "x/avatar.usda"]
        assert build_parser(argv).parse_args(argv).out == "x/avatar.usda"
