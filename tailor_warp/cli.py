"""The ``tailor`` command.

Each subcommand maps onto one stage and lives in a command module with two functions:
``add_arguments(parser)`` and ``run(args) -> int`` (the exit code). This file only dispatches,
so stages stay independent and ``tailor --help`` imports nothing heavy. A command module sits at
the top level (``<name>_command.py``) when its stage package's ``__init__`` loads Warp or scipy:
importing ``tailor_warp.fit.command`` would run ``tailor_warp/fit/__init__`` first.

Exit codes (docs/ARCHITECTURE.md): 0 success, 2 bad input (one line on stderr, no traceback), 3 a check ran
and failed, 1 a bug.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import sys
from collections.abc import Sequence

from tailor_warp import __version__
from tailor_warp.errors import InvalidParameterError, TailorError, unknown_name_error

# subcommand -> (module with add_arguments/run, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "generate": ("tailor_warp.generate_command", "generate an avatar from a prompt: body, fitted garments, simcheck, USD"),
    "bench": ("tailor_warp.bench.command", "run a benchmark and print its figures"),
    "parse": ("tailor_warp.parse.command", "parse a prompt into an AvatarSpec (rules offline, or an LLM endpoint)"),
    "batch": ("tailor_warp.batch_command", "generate one avatar per prompt of a file, resumable, in parallel"),
    "body": ("tailor_warp.body.command", "build a body (Anny) and write it as a USD avatar"),
    "templates": ("tailor_warp.templates_command", "list, build and import garment templates"),
    "fit": ("tailor_warp.fit_command", "fit a template to an avatar's body (NJF; measurement or ISM guidance)"),
    "simcheck": ("tailor_warp.simcheck_command", "drape the garments on the body with Newton cloth and certify them READY / NOT READY"),
    "hair": ("tailor_warp.hair.command", "(re)groom an avatar: strands grown on the scalp and face, clear of body and garments"),
    "pattern": ("tailor_warp.pattern_command", "export a garment's sewing pattern as SVG and GarmentCode-style JSON"),
    "texture": ("tailor_warp.texture_command", "retexture an avatar's garments: procedural fabrics or multi-view diffusion, in pattern UVs"),
    "export": ("tailor_warp.export.command", "write an avatar (body, garments, hair) as a glTF 2.0 binary (.glb)"),
    "gallery": ("tailor_warp.gallery.command", "write OUT/index.html: a static page of a batch's avatars, with 3D views"),
    "preview": ("tailor_warp.preview_command", "render the front/side/back preview sheet of an avatar folder (optionally at a drape time)"),
    "package": ("tailor_warp.package_command", "write an avatar folder as one validating .usdz (UsdUtils)"),
}


def assignment(text: str) -> tuple[str, str]:
    """An argparse ``type`` for ``NAME=VALUE`` options (``--param gender=0.2``)."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"{text!r} is not NAME=VALUE")
    return name.strip(), value.strip()


def srgb_color(text: str, words: dict[str, tuple[float, float, float]], what: str = "colour") -> tuple[float, float, float]:
    """An sRGB colour in [0, 1] from one of ``words`` or ``#rrggbb`` (``--color`` options)."""
    word = text.strip().lower()
    if word.startswith("#"):
        if len(word) != 7 or any(c not in "0123456789abcdef" for c in word[1:]):
            raise InvalidParameterError(f"{what} {text!r} is not #rrggbb: expected six hex digits after '#'")
        return tuple(int(word[i : i + 2], 16) / 255.0 for i in (1, 3, 5))  # type: ignore[return-value]
    if word not in words:
        raise unknown_name_error(what, word, words)
    return words[word]


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line on stderr with exit code 2, like our own errors."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def build_parser(argv: Sequence[str] = ()) -> argparse.ArgumentParser:
    """The top-level parser; only the command named in ``argv`` gets its arguments (and import).

    Importing one stage's command module per call keeps ``tailor --help`` fast and keeps one
    stage's import failure from breaking every other command.
    """
    parser = _Parser(prog="tailor", description="Text to CG-ready 3D avatars as layered USD.")
    parser.add_argument("--version", action="version", version=f"tailor-warp {__version__}")
    parser.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    chosen = next((a for a in argv if a in COMMANDS), None)
    for name, (module, help_text) in COMMANDS.items():
        command = sub.add_parser(name, help=help_text, description=help_text)
        command.set_defaults(_module=module)
        if name == chosen:
            importlib.import_module(module).add_arguments(command)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``tailor`` command; returns the exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(argv)
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.INFO, format="%(message)s")
    if args.command not in (None, "parse"):  # parsing imports no Warp; keep it light
        import warp as wp

        # Warp logs every module load at INFO: noise for a user unless they asked for detail.
        wp.config.log_level = wp.LOG_DEBUG if args.verbose else wp.LOG_WARNING
    if args.command is None:
        parser.print_help()
        return 2
    try:
        return int(importlib.import_module(args._module).run(args) or 0)
    except TailorError as exc:
        print(f"tailor {args.command}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"tailor {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
