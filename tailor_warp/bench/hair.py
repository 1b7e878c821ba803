"""``tailor bench hair [--styles straight,curly] [--densities preview,render] [--device D]``: seconds per groom.

Grows each style's groom (long where the style takes a length, no facial hair) on the default
Anny body without garments, once untimed at 500 strands so that Warp's kernel compilation (and
CUDA's start) is not counted: the figures are warm. Then times ``grow_hair`` (roots, guides,
children, eyebrows, trimming and the collision pass, the penetration measure and the copy back to
the host). Keys: style, density, strands (scalp children), points_per_strand, points (all render
grooms), seconds, phases (``grow_hair``'s seconds per phase, each closed by a device synchronise:
roots, guides, children, collide, report; see ``tailor_warp.hair.groom``), device, target_seconds
and target_met where issue 13 sets a target for that density and device (20k strands x 16 points
in at most 5 s on the CPU; 100k x 32 in at most 1 s on a GPU), plus cpu_seconds (this process's
user + system time: on a GPU, the host's share of the wall time) and the 1-minute load average,
since the CPU may be shared.
"""

from __future__ import annotations

import argparse
import os
import resource

# issue 13's targets: (density, on a GPU) -> seconds
TARGET_SECONDS = {("preview", False): 5.0, ("render", True): 1.0}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--styles", default="straight", help="comma-separated styles (default straight)")
    parser.add_argument("--densities", default="preview,render", help="comma-separated densities (default preview,render)")
    parser.add_argument("--device", default=None, help="cpu, cuda or cuda:N")


def measure(args: argparse.Namespace) -> list[dict]:
    import time

    from tailor_warp.body import build_body
    from tailor_warp.devices import resolve_device
    from tailor_warp.hair import grow_hair
    from tailor_warp.spec import HairSpec

    device = resolve_device(args.device)
    body = build_body()
    rows = []
    for style in [s.strip() for s in args.styles.split(",") if s.strip()]:
        spec = HairSpec(style=style, length="long")
        grow_hair(spec, body, strands=500, device=device)  # compile
        for density in [d.strip() for d in args.densities.split(",") if d.strip()]:
            cpu = _cpu_seconds()
            started = time.perf_counter()
            hair = grow_hair(spec, body, density=density, device=device)
            seconds = time.perf_counter() - started
            scalp = hair.groom("Scalp")
            figures = hair.figures()
            target = TARGET_SECONDS.get((density, device.startswith("cuda")))
            rows.append({
                "style": style,
                "density": density,
                "strands": scalp.strands if scalp else 0,
                "points_per_strand": scalp.points_per_strand if scalp else 0,
                "points": figures["points"],
                "seconds": round(seconds, 3),
                "phases": figures["phases"],
                "cpu_seconds": round(_cpu_seconds() - cpu, 3),
                "device": device,
                "target_seconds": target,
                "target_met": None if target is None else seconds <= target,
                "load_1min": round(os.getloadavg()[0], 2),
            })
    return rows


def _cpu_seconds() -> float:
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime
