"""The settle: the fitted garments hung on the body under full gravity, delivered as they rest.

A fitted garment is the shape the fit asked for, held up by nothing. The settle first flattens
each garment's pattern again from its fitted shape (:mod:`tailor_warp.flatten`: the
pattern the fitted garment is sewn from), then drapes all garments together on the body, resting
on those patterns, until static equilibrium (the drape's own stop rule: 30 frames at full gravity,
then static for ``settle_frames`` and verified over ``verify_frames`` more), for at most
``SETTLE_FRAMES`` frames; then it flattens the patterns again from that rest shape and drapes
again (``SETTLE_PASSES`` in all). The first pass ramps gravity up, as every drape from a fitted
shape does; the later ones start from a garment already resting under its weight, so they begin at
full gravity (a ramp would unload it and let it spring back first). The first pass also drapes
without friction against the body: a garment the fit left where friction alone holds it (a
waistband longer than the waist it sits on) slides to where the body's shape holds it, instead of
stopping short under the static rule and creeping on in every later drape; the later passes have
the fabrics' friction. A waistband keeps its cut length in every flatten, let out to pass round a
garment worn under it, and is interfaced (:mod:`tailor_warp.waistband`). Where the fabric has slack it
folds; where the fit left it curved in a way the pattern cannot sew, it relaxes. The last frame
becomes the garment's ``vertices``; the fitted shape stays in ``fitted_vertices``.
"""

from __future__ import annotations

import dataclasses
import logging
from dataclasses import dataclass

import numpy as np

from tailor_warp.errors import InvalidParameterError, check_range
from tailor_warp.flatten import flattened_pattern
from tailor_warp.sim.drape import Cloth, DrapeSettings, drape
from tailor_warp.sim.scene import SceneCache
from tailor_warp.sim.simcheck import garment_fabric, garment_pattern
from tailor_warp.types import Body, Garment
from tailor_warp.uv_layout import pack_pieces
from tailor_warp.waistband import interfaced_faces

log = logging.getLogger(__name__)

# 3 s at 60 fps: a garment on a standing body comes to rest within a second of full gravity; one
# still moving at 3 s is not coming to rest (simcheck then says so), more frames would only cost time
SETTLE_FRAMES = 180
SETTLE = DrapeSettings(frames=SETTLE_FRAMES)
# flatten-and-drape passes: the first relaxes what the fitted shape's pattern cannot sew and lets
# the garment slide to where the body holds it, each later one flattens the pattern from the last
# rest shape and lets the garment relax onto it again: the relaxation slows as the static rule is
# approached, and a new pattern restarts it (benchmarks/results/settle-thresholds-cpu.md; a third
# pass, once the drape's solve converged: benchmarks/results/cpu-2026-12-24-d/)
SETTLE_PASSES = 3
# after the first pass, a frame is static when at most non_static_percent of the vertices moved more
# than this [m]: a third of simcheck's (GarmentCode's) 0.3 mm. A skirt hanging from its waistband
# creeps toward rest at 0.1 mm a frame at the hem, static by GarmentCode's rule, and a re-drape of it
# then moves it 2-3 mm on average; the first pass, sliding without friction, keeps the usual rule
SETTLE_STATIC_MOTION = 1.0e-4


@dataclass
class SettleReport:
    """What the settle did: per pass where it came to rest, what it all cost, and per garment the
    final pattern's report (``flatten``: panel areas against the pattern the garment came with,
    seam mismatch, strain of the shape it was flattened from) and how far the garment moved from
    its fitted shape [m]."""

    frames: list[int]
    settled_frame: list[int | None]
    seconds: float
    garments: dict[str, dict]
    stop_reason: str = ""

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


def panel_of_uv(garment: Garment) -> np.ndarray:
    """The panel (T,) of every pattern point."""
    out = np.zeros(len(garment.uv), dtype=np.int64)
    out[np.asarray(garment.uv_faces).ravel()] = np.repeat(np.asarray(garment.panel_of_face), 3)
    return out


def _reflattened(garment: Garment, template: np.ndarray | None, under: list[np.ndarray]) -> tuple[Garment, dict | None]:
    """The garment with its pattern flattened again from its vertices (st repacked from it); ``under``
    are the other garments' vertices, which its waistband passes round where it is worn over them."""
    if garment.pattern_uv is None:
        return garment, None
    pattern, report = flattened_pattern(garment, template, under)
    # the texture layout follows the pattern it packs, so st and the pattern keep one shape
    return dataclasses.replace(garment, pattern_uv=pattern, uv=pack_pieces(pattern, panel_of_uv(garment))), report.to_dict()


def settle(body: Body, garments: list[Garment], settings: DrapeSettings = SETTLE, device: str | None = None,
           progress: bool = True, passes: int = SETTLE_PASSES) -> tuple[list[Garment], SettleReport]:
    """The garments re-flattened and settled on ``body`` (in the order given), and the report.

    Each of ``passes`` flattens every pattern from the garment's current shape, then drapes the
    garments on those patterns until they rest; the last pass's pattern is the delivered one.
    """
    from tailor_warp.devices import resolve_device

    if not garments:
        raise InvalidParameterError("settle needs at least one garment: got none")
    check_range("settle", "passes", passes, 1, 10)
    device = resolve_device(device)
    templates = [g.pattern_uv for g in garments]
    bands = [interfaced_faces(g) for g in garments]  # from the fitted shape, the same strip in every pass
    current, details = list(garments), {g.name: {} for g in garments}
    frames, settled_frames, seconds = [], [], 0.0
    models = SceneCache()  # one Newton model for every pass: the meshes stay, their rest shapes change
    for done in range(passes):
        flattened = []
        for k, (g, template) in enumerate(zip(current, templates)):
            g, report = _reflattened(g, template, [o.vertices for o in current[:k] + current[k + 1:]])
            flattened.append(g)
            details[g.name]["flatten"] = report
        cloths = [Cloth(g.name, g.vertices, g.faces, garment_fabric(g, None), pattern=garment_pattern(g), interfaced=band)
                  for g, band in zip(flattened, bands)]
        this_pass = dataclasses.replace(settings, gravity_ramp_frames=0) if done else dataclasses.replace(settings, friction_scale=0.0)
        strict = {"static_motion": SETTLE_STATIC_MOTION} if done else {}
        run = drape(body.vertices, body.faces, cloths, this_pass, device=device, progress=progress, models=models, **strict)
        seconds += run.seconds
        frames.append(run.frames)
        settled_frames.append(run.settled_frame)
        if run.stopped_frame is not None:
            # a drape that blew up has no rest shape to deliver: keep the fitted garments, say why
            log.warning("settle: %s; delivering the fitted garments", run.stop_reason)
            return list(garments), SettleReport(frames, settled_frames, seconds, details, run.stop_reason)
        if run.settled_frame is None:
            log.warning("settle: the garments had not come to rest after %d frames", run.frames)
        current = [dataclasses.replace(g, vertices=p[-1].astype(np.float64)) for g, p in zip(flattened, run.positions)]
    out = []
    for g, fitted in zip(current, garments):
        moved = np.linalg.norm(g.vertices - fitted.vertices, axis=1)
        details[g.name].update(moved_mean=float(moved.mean()), moved_max=float(moved.max()))
        out.append(dataclasses.replace(g, fitted_vertices=np.asarray(fitted.vertices, dtype=np.float64)))
    return out, SettleReport(frames, settled_frames, seconds, details)


__all__ = ["SETTLE", "SETTLE_FRAMES", "SETTLE_PASSES", "SETTLE_STATIC_MOTION", "SettleReport", "panel_of_uv", "settle"]
