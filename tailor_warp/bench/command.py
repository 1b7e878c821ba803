"""``tailor bench NAME [--json]``: run one benchmark module and print what it measured."""

from __future__ import annotations

import argparse
import importlib
import json

# benchmark name -> module exposing add_arguments(parser) and measure(args) -> dict | list[dict]
BENCHMARKS: dict[str, str] = {
    "body": "tailor_warp.bench.body",
    "njf": "tailor_warp.bench.njf",
    "fit": "tailor_warp.bench.fit",
    "ism": "tailor_warp.bench.ism",
    "sim": "tailor_warp.bench.sim",
    "garments": "tailor_warp.bench.garments",
    "generate": "tailor_warp.bench.generate",
    "batch": "tailor_warp.bench.batch",
    "texture": "tailor_warp.bench.texture",
    "texture-diffusion": "tailor_warp.bench.texture_diffusion",
    "parse": "tailor_warp.bench.parse",
    "hair": "tailor_warp.bench.hair",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="benchmark", metavar="NAME", required=True, parser_class=_lazy(type(parser)))
    for name, module in BENCHMARKS.items():
        bench = sub.add_parser(name, help=f"benchmark: {name}")
        bench.add_argument("--json", action="store_true", help="print one JSON object (or one per line for several sizes)")
        bench.set_defaults(_bench_module=module)


def _lazy(base: type[argparse.ArgumentParser]) -> type[argparse.ArgumentParser]:
    """A parser class that imports its benchmark's module (and adds its options) only when chosen,
    so one benchmark's missing dependency does not break the others."""

    class LazyBenchParser(base):  # type: ignore[misc, valid-type]
        def parse_known_args(self, args=None, namespace=None):
            module = self.get_default("_bench_module")
            if module and not getattr(self, "_loaded", False):
                self._loaded = True
                importlib.import_module(module).add_arguments(self)
            return super().parse_known_args(args, namespace)

    return LazyBenchParser


def run(args: argparse.Namespace) -> int:
    results = importlib.import_module(args._bench_module).measure(args)
    rows = results if isinstance(results, list) else [results]
    for row in rows:
        if args.json:
            print(json.dumps(row))
        else:
            print("  ".join(f"{k}={_fmt(v)}" for k, v in row.items()))
    return 0


def _fmt(value: object) -> str:
    return f"{value:.4g}" if isinstance(value, float) else str(value)
