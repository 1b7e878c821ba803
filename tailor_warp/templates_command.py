"""``tailor templates``: list the template library, build a template onto an avatar, import a garment.

    tailor templates list [--json] [--library DIR]
    tailor templates build tshirt --avatar out/avatar.usda [--param ease=0.15 --param sleeve=elbow]
    tailor templates import jacket.obj --name my_jacket --category upper [--library DIR] [--avatar out/avatar.usda]

``build`` reads the body from the avatar, builds the garment for it and adds
``garments/<name>.usdc`` to the avatar as a payload. ``import`` repairs the mesh, aligns it to the
avatar's body (or an average body) and stores it in the user library, where ``build`` and
``tailor fit --library DIR`` find it by name.
"""

from __future__ import annotations

import argparse
import json
import logging
import os
from pathlib import Path

from tailor_warp.cli import assignment

log = logging.getLogger(__name__)

DEFAULT_LIBRARY = Path(os.environ.get("XDG_DATA_HOME", Path.home() / ".local" / "share")) / "tailor-warp" / "templates"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    sub = parser.add_subparsers(dest="action", metavar="ACTION", required=True, parser_class=type(parser))
    listing = sub.add_parser("list", help="list built-in and library templates")
    listing.add_argument("--json", action="store_true", help="print the entries as JSON")
    listing.add_argument("--library", action="append", default=[], metavar="DIR", help="a user template library (repeatable)")

    build = sub.add_parser("build", help="build a template for an avatar's body and add it as a garment layer")
    build.add_argument("name", metavar="NAME", help="template name (see 'tailor templates list')")
    build.add_argument("--avatar", required=True, metavar="PATH", help="avatar.usda written by 'tailor body'")
    build.add_argument("--param", action="append", default=[], type=assignment, metavar="NAME=VALUE",
                       help="design parameter, e.g. ease=0.15, sleeve=elbow, length=knee, flare=1.8")
    build.add_argument("--library", action="append", default=[], metavar="DIR", help="a user template library (repeatable)")
    build.add_argument("--id", metavar="ID", help="garment name in the avatar (default: the template name)")

    imp = sub.add_parser("import", help="import an OBJ, glTF/GLB or USD garment into a template library")
    imp.add_argument("file", metavar="FILE", help="the garment mesh (.obj, .gltf, .glb, .usd, .usda, .usdc, .ply, .stl)")
    imp.add_argument("--name", required=True, metavar="N", help="template name to store it under")
    imp.add_argument("--category", choices=("upper", "lower", "full"), help="garment category (default: guessed)")
    imp.add_argument("--library", default=str(DEFAULT_LIBRARY), metavar="DIR", help=f"user template library (default {DEFAULT_LIBRARY})")
    imp.add_argument("--avatar", metavar="PATH", help="align to this avatar's body (default: an average body)")
    imp.add_argument("--description", default="", help="words the prompt parser matches against")
    imp.add_argument("--units", choices=("m", "cm", "mm", "in"), help="the file's length unit (default: from the file, or guessed)")


def run(args: argparse.Namespace) -> int:
    if args.action == "list":
        return _list(args)
    if args.action == "build":
        return _build(args)
    return _import(args)


def _list(args: argparse.Namespace) -> int:
    from tailor_warp.template_library import list_templates

    templates = list_templates(args.library)
    if args.json:
        print(json.dumps([{**t.to_dict(), "folder": str(t.folder)} for t in templates], indent=2))
        return 0
    width = max(len(t.name) for t in templates)
    for t in templates:
        print(f"{t.name:<{width}}  {t.category:<5}  {t.family:<8}  {t.description}")
    return 0


def _build(args: argparse.Namespace) -> int:
    from tailor_warp.body import read_body
    from tailor_warp.garments.build import build_garment
    from tailor_warp.sim.fabrics import fabric_named
    from tailor_warp.template_library import find_template
    from tailor_warp.usd.garment import write_garment_layer

    find_template(args.name, args.library)  # an unknown name fails before the body is read
    body = read_body(args.avatar)
    garment = build_garment(args.name, body, dict(args.param), library_dirs=args.library, name=args.id, show_progress=True)
    layer = write_garment_layer(args.avatar, garment, fabric=fabric_named(garment.fabric))
    log.info("wrote %s: %s, %d vertices, %d triangles", layer, garment.template, len(garment.vertices), len(garment.faces))
    return 0


def _import(args: argparse.Namespace) -> int:
    from tailor_warp.garments.importer import import_garment, read_mesh, repaired

    repaired(read_mesh(args.file), args.name)  # an unusable file fails before the body is built
    if args.avatar:
        from tailor_warp.body import read_body

        body = read_body(args.avatar)
    else:
        from tailor_warp.body import build_body

        body = build_body()
    garment = import_garment(args.file, body, args.name, category=args.category, library_dir=args.library,
                             description=args.description, units=args.units)
    log.info("imported %s into %s as %r (%s, %d vertices)", args.file, args.library, garment.name, garment.category,
             len(garment.vertices))
    return 0
