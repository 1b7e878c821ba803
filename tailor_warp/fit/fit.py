"""``fit_garment``: Tailor's geometry-aware deformation (section 3.3) of one garment on one body.

Adam over the per-face Jacobians J of the garment minimizes

    L = lambda_g L_guidance + lambda_coll L_coll + lambda_blk L_blk + lambda_sym L_sym
        + lambda_lap L_lap + lambda_nc L_nc + lambda_angle L_angle

with vertices recovered from J by the template's prefactored Poisson system each iteration (plus one
optimized translation of the whole garment, see ``FitSettings.free_translation``), so the topology
and the UVs come out exactly as they went in: only positions change. As in the paper,
everything happens in a frame where the garment spans [-1, 1] (the body gets the same transform),
which is what the paper's loss weights and eps = 0.005 are tuned for. The frame keeps x = 0 fixed,
so the symmetry plane stays the mirror plane of L_sym. L_angle, not in the paper, keeps the fitted
triangles' corners from closing (see ``FitSettings`` and :mod:`tailor_warp.kernels.regularizers`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import time
from collections.abc import Iterator, Sequence
from typing import Protocol

import numpy as np
import torch
import trimesh

from tailor_warp.devices import resolve_device
from tailor_warp.errors import CheckFailedError, InvalidMeshError, InvalidParameterError, unknown_name_error
from tailor_warp.fit.cylinders import blocking_cylinders
from tailor_warp.fit.graph import graph_steps
from tailor_warp.fit.measure import GarmentMeasures, MeasureGuidance
from tailor_warp.fit.report import (
    FitReport,
    TargetResult,
    area_samples,
    flipped_faces,
    folded_faces,
    inside_cylinders,
    mirror_error_mm,
)
from tailor_warp.fit.settings import MEASURE_WEIGHT, FitSettings
from tailor_warp.fit.targets import resolve_targets
from tailor_warp.fit.verdict import PENETRATION_DEPTH, body_signed_distance, fit_checks, min_corner_deg, target_measure
from tailor_warp.gpu_busy import span
from tailor_warp.kernels import (
    angle_barrier_loss,
    blocking_loss,
    body_mesh,
    collision_loss,
    cylinders,
    jacobians_from_vertices,
    laplacian_loss,
    mirror_grid,
    normal_consistency_loss,
    poisson_system,
    sample_surface,
    surface_topology,
    symmetry_loss,
    vertices_from_jacobians,
)
from tailor_warp.progress import progress_bar
from tailor_warp.spec import GARMENT_CATEGORIES, GarmentSpec
from tailor_warp.types import Body, Garment

log = logging.getLogger(__name__)

REPORT_SAMPLES = 50_000
# a NaN, once in the Jacobians, stays there: a diverged fit is caught within this many iterations
DIVERGENCE_CHECK_EVERY = 25


class Guidance(Protocol):
    """What drives the shape: a loss of the normalized vertices at one iteration.

    A guidance whose ``capturable`` attribute is true can be captured in a CUDA graph
    (:mod:`tailor_warp.fit.graph`) and is then given ``iteration`` as a 0-d int64 device tensor;
    any other is called with an int, iteration by iteration.
    """

    def loss(self, vertices: torch.Tensor, faces: torch.Tensor, iteration: int | torch.Tensor, iterations: int) -> torch.Tensor: ...


def normalization(vertices: np.ndarray) -> tuple[np.ndarray, float]:
    """``(center, scale)`` taking ``vertices`` into [-1, 1] by ``(v - center) / scale``; center x = 0."""
    lo, hi = vertices.min(0), vertices.max(0)
    center = np.array([0.0, 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])])
    scale = float(max(np.abs(vertices[:, 0]).max(), 0.5 * (hi[1] - lo[1]), 0.5 * (hi[2] - lo[2])))
    return center, scale


def fit_garment(garment: Garment, body: Body, garment_spec: GarmentSpec, guidance: str | Guidance = "measure",
                settings: FitSettings | None = None, progress: bool = False) -> tuple[Garment, FitReport]:
    """The garment fitted to ``body`` and the report of the fit.

    ``guidance`` is ``"measure"`` (targets from ``garment_spec.fit``) or an object with a
    ``loss(vertices, faces, iteration, iterations)`` method, such as
    :class:`tailor_warp.fit.ism.ISMGuidance`. L_sym is on when ``garment_spec.symmetric_geometry``.
    """
    return fit_garments([(garment, garment_spec, guidance)], body, settings, progress)[0]


def fit_garments(items: Sequence[tuple[Garment, GarmentSpec, str | Guidance]], body: Body, settings: FitSettings | None = None,
                 progress: bool = False) -> list[tuple[Garment, FitReport]]:
    """Each ``(garment, garment_spec, guidance)`` of ``items`` fitted to ``body``, as by :func:`fit_garment`.

    On CUDA the garments iterate together: each garment's iteration runs on a stream of its own
    and one CUDA graph holds all of them, so an iteration of the whole outfit is one launch and
    one garment's short kernels fill the GPU beside the other's (a garment whose iteration cannot
    be captured iterates alone, eagerly). The garments share nothing but the body, so each ends where its own fit
    would, up to the GPU's atomic float sums; Adam can grow those into millimetres along a free
    translation whose gradient is only that noise, as it does between two runs of one fit. On the CPU, where Warp runs one thread, they are
    fitted one after another, each exactly as alone. A report's ``seconds`` is its garment's
    setup and readback plus the iterations' time, which on CUDA the garments share.
    """
    settings = settings or FitSettings()
    if settings.iterations < 0:
        raise InvalidParameterError(f"fit iterations {settings.iterations} is negative: expected 0 or more")
    if settings.samples is not None and settings.samples < 1:
        raise InvalidParameterError(f"fit samples {settings.samples} is not positive: expected at least 1")
    if settings.symmetry not in ("vertices", "samples"):
        raise InvalidParameterError(f"symmetry points {settings.symmetry!r} are unknown: expected 'vertices' or 'samples'")
    for garment, _, _ in items:
        if garment.category not in GARMENT_CATEGORIES:
            raise unknown_name_error("garment category", garment.category, GARMENT_CATEGORIES)
        if not np.isfinite(garment.vertices).all():
            raise InvalidMeshError(f"garment {garment.name!r} has NaN or infinite vertices: expected finite coordinates")
    device = resolve_device(settings.device)
    settings = dataclasses.replace(settings, samples=settings.samples_on(device))

    def run(fits: list[_GarmentFit]) -> list[tuple[Garment, FitReport]]:
        looping = time.perf_counter()
        with span("fit iterations"):  # named in a profiler's trace (tailor_warp.gpu_busy), free without one
            outputs = _iterate(fits, settings, device, progress)
        shared = time.perf_counter() - looping
        return [fit.result(shared, losses) for fit, losses in zip(fits, outputs)]

    if not device.startswith("cuda"):
        return [run([_GarmentFit(garment, body, spec, guidance, settings, device)])[0] for garment, spec, guidance in items]
    fits = [_GarmentFit(garment, body, spec, guidance, settings, device) for garment, spec, guidance in items]
    # every capturable garment in one graph; one that is not (ISM, a template past the dense solve) alone, eagerly
    groups = [group for group in [[f for f in fits if f.capturable]] + [[f] for f in fits if not f.capturable] if group]
    results = {id(fit): result for group in groups for fit, result in zip(group, run(group))}
    return [results[id(fit)] for fit in fits]


class _GarmentFit:
    """One garment's fit: its frame, losses and optimized variables, one :meth:`step` per
    iteration, and :meth:`result` at the end."""

    def __init__(self, garment: Garment, body: Body, garment_spec: GarmentSpec, guidance: str | Guidance,
                 settings: FitSettings, device: str):
        started = time.perf_counter()
        self.garment, self.body, self.settings = garment, body, settings
        template = np.asarray(garment.vertices, dtype=np.float64)
        center, scale = normalization(template)
        self.center, self.scale = center, scale
        body_mesh_m = body_mesh(body.vertices, body.faces, device=device)
        measures = GarmentMeasures(garment, body, body_mesh_m, device=device)
        before = {k: float(v) for k, v in measures.measure(torch.as_tensor(template, device=device), seed=settings.seed).items()}
        self.targets = resolve_targets(garment_spec.fit, body, before, garment.design, as_modelled=not garment.design)
        if isinstance(guidance, str):
            if guidance != "measure":
                raise InvalidParameterError(f"guidance {guidance!r} is not built in: expected 'measure' or a guidance object (ISMGuidance)")
            self.guide: Guidance = MeasureGuidance(measures, self.targets, center, scale)
            self.guidance_name = "measure"
            self.weight = MEASURE_WEIGHT if settings.lambda_guidance is None else settings.lambda_guidance
        else:
            self.guide, self.guidance_name = guidance, type(guidance).__name__
            self.weight = 1.0 if settings.lambda_guidance is None else settings.lambda_guidance

        normalized = (template - center) / scale
        ends, directions, radii, _ = blocking_cylinders(body, garment.category)
        self.blockers_m = (ends, directions, radii)
        self.blockers = cylinders((ends - center) / scale, directions, radii / scale)
        self.body_n = body_mesh((body.vertices - center) / scale, body.faces, device=device)
        self.system = poisson_system(normalized, garment.faces, device=device)
        self.topology = surface_topology(normalized, garment.faces, device=device)
        self.faces = torch.as_tensor(garment.faces, dtype=torch.int64, device=device)
        jacobians = jacobians_from_vertices(self.system, torch.as_tensor(normalized, dtype=torch.float32, device=device))
        self.jacobians = jacobians.detach().requires_grad_(True)
        # The Poisson solve keeps the garment's centroid, so without a free translation a longer hem
        # would have to push the waistband up by half the change (and a skirt's waist into L_blk).
        self.translation = torch.zeros(3, dtype=torch.float32, device=device, requires_grad=settings.free_translation)
        self.capturable = (settings.cuda_graph and device.startswith("cuda") and self.system.capturable
                           and getattr(self.guide, "capturable", False))
        self.optimizer: torch.optim.Adam | None = None  # made by start(), once the fit knows whether it is captured
        self.captured = False
        self.symmetric = garment_spec.symmetric_geometry
        # the vertex Chamfer is exact only on a mesh that is its own mirror image (every vertex has a partner)
        self.mirror_vertices = settings.symmetry == "vertices" and bool((np.asarray(garment.mirror) >= 0).all())
        # L_sym's neighbour search box, fixed so no iteration reads the points back: the template's
        # box (it spans [-1, 1]) with room for the fit to grow it by half
        extent = np.abs(normalized).max(0)
        self.symmetry_box = 1.5 * np.stack([-extent, extent])
        self.grid = mirror_grid(device) if self.symmetric else None  # rebuilt in place each iteration, as a CUDA graph needs
        self.area = float(trimesh.triangles.area(normalized[garment.faces]).sum())  # sizes the mirror grid's cells
        self.setup_seconds = time.perf_counter() - started

    def start(self, captured: bool) -> None:
        """The optimizer, built for replay from a CUDA graph when ``captured``."""
        params = [self.jacobians, self.translation] if self.settings.free_translation else [self.jacobians]
        self.optimizer = torch.optim.Adam(params, lr=self.settings.lr, capturable=captured)
        self.captured = captured

    def vertices(self) -> torch.Tensor:
        """The garment's normalized vertices at the current Jacobians."""
        return vertices_from_jacobians(self.system, self.jacobians) + self.translation

    def step(self, it: int | torch.Tensor) -> dict[str, torch.Tensor]:
        """One iteration: the losses at the current Jacobians, then an Adam step; returns the
        weighted terms and their sum."""
        s = self.settings
        v = self.vertices()
        points, _, _ = sample_surface(v, self.faces, s.samples, seed=s.seed * 1_000_003 + it)
        terms = {
            "guidance": self.weight * self.guide.loss(v, self.faces, it, s.iterations),
            "coll": s.lambda_coll * collision_loss(points, self.body_n, eps=s.eps),
            "blk": s.lambda_blk * blocking_loss(points, self.blockers),
            "lap": s.lambda_lap * laplacian_loss(v, self.topology, kind=s.laplacian),
            "nc": s.lambda_nc * normal_consistency_loss(v, self.topology),
            "angle": s.lambda_angle * angle_barrier_loss(v, self.topology, s.angle_barrier_deg),
        }
        if self.symmetric:
            terms["sym"] = s.lambda_sym * symmetry_loss(v if self.mirror_vertices else points, bounds=self.symmetry_box,
                                                        grid=self.grid, area=self.area)
        loss = sum(terms.values())
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return {"loss": loss.detach(), **{k: t.detach() for k, t in terms.items()}}

    def result(self, iterations_seconds: float, outputs: dict[str, torch.Tensor]) -> tuple[Garment, FitReport]:
        """The fitted garment and its report, after ``iterations_seconds`` of iterations ending at ``outputs``."""
        started = time.perf_counter()
        with torch.no_grad():
            fitted_n = self.vertices().double().cpu().numpy()
        fitted = dataclasses.replace(self.garment, vertices=fitted_n * self.scale + self.center)
        seconds = self.setup_seconds + iterations_seconds + time.perf_counter() - started
        with span("fit report"):
            report = _report(self.garment, fitted, self.body, self.blockers_m, self.targets, self.symmetric, self.guidance_name,
                             self.settings, (seconds, iterations_seconds), {k: float(t) for k, t in outputs.items() if k != "loss"},
                             self.captured)
        return fitted, report


def _iterate(fits: list[_GarmentFit], settings: FitSettings, device: str, progress: bool) -> list[dict[str, torch.Tensor]]:
    """``settings.iterations`` iterations of every fit, side by side; each fit's last outputs."""
    captured = all(fit.capturable for fit in fits)
    for fit in fits:
        fit.start(captured)
    streams = [torch.cuda.Stream(device=device) for _ in fits] if len(fits) > 1 else None

    def step(it: int | torch.Tensor) -> list[dict[str, torch.Tensor]]:
        """Every fit's iteration; with several (on CUDA), each on a stream of its own forked from
        and joined back to the current one (inside a capture, the graph's branches)."""
        if streams is None:
            return [fits[0].step(it)]
        here = torch.cuda.current_stream(device)
        outputs = []
        for fit, stream in zip(fits, streams):
            stream.wait_stream(here)
            with torch.cuda.stream(stream):
                outputs.append(fit.step(it))
        for stream in streams:
            here.wait_stream(stream)
        return outputs

    steps = graph_steps(step, settings.iterations, device) if captured else map(step, range(settings.iterations))
    outputs: list[dict[str, torch.Tensor]] = [{} for _ in fits]
    names = ", ".join(fit.garment.name for fit in fits)
    cpu_threads = 1 if device == "cpu" else None
    with progress_bar(f"fitting {names}", settings.iterations, progress) as advance, _torch_threads(cpu_threads):
        for it, outputs in enumerate(steps):
            # Reading the loss waits for the device, which on CUDA would stall every iteration's
            # launches; look every DIVERGENCE_CHECK_EVERY iterations (the first one included).
            if it % DIVERGENCE_CHECK_EVERY == 0 or it == settings.iterations - 1:
                for fit, out in zip(fits, outputs):
                    if not torch.isfinite(out["loss"]):
                        # a failed check (exit 3), not bad input: the garment and spec were valid, the fit did not hold
                        raise CheckFailedError(f"fit of {fit.garment.name!r} diverged by iteration {it} (loss {out['loss'].item()}): "
                                               "check the garment is roughly aligned with the body")
            advance()
    return outputs


def _report(garment: Garment, fitted: Garment, body: Body, blockers, targets, symmetric: bool, guidance: str,
            settings: FitSettings, seconds: tuple[float, float], losses: dict[str, float], cuda_graph: bool) -> FitReport:
    """The report of a fit, every figure measured by :mod:`tailor_warp.fit.verdict` and
    :mod:`tailor_warp.fit.report`, not by the losses."""
    rng = np.random.default_rng(settings.seed + 1)
    samples_before = area_samples(garment.vertices, garment.faces, REPORT_SAMPLES, rng)
    samples_after = area_samples(fitted.vertices, fitted.faces, REPORT_SAMPLES, rng)
    depth_before = -body_signed_distance(samples_before, body)
    depth_after = -body_signed_distance(samples_after, body)
    measured = {t.kind: (t, target_measure(t.kind, fitted.vertices, garment, body, t.value, settings.seed)) for t in targets}
    incoming = {t.kind: target_measure(t.kind, garment.vertices, garment, body, t.value, settings.seed) for t in targets}
    flipped = flipped_faces(garment.vertices, fitted.vertices, garment.faces)
    results = [TargetResult(t.kind, t.source, t.value, _value(incoming[t.kind]), _value(m), _error(m),
                            m.spread_cm if m else None, dict(m.parts) if m else {}) for t, m in measured.values()]
    return FitReport(
        template=garment.template, guidance=guidance, vertices=len(garment.vertices), faces=len(garment.faces),
        iterations=settings.iterations, seconds=seconds[0], samples=settings.samples,
        penetration_share=float((depth_after > PENETRATION_DEPTH).mean()),
        penetration_max_mm=float(max(depth_after.max(), 0.0) * 1000.0),
        penetration_share_before=float((depth_before > PENETRATION_DEPTH).mean()),
        blocked_share=float(inside_cylinders(samples_after, *blockers).mean()),
        blocked_share_before=float(inside_cylinders(samples_before, *blockers).mean()),
        symmetry_error_mm=mirror_error_mm(samples_after) if symmetric else None,
        min_angle_before_deg=min_corner_deg(garment.vertices, garment.faces),
        min_angle_after_deg=min_corner_deg(fitted.vertices, fitted.faces),
        flipped_faces=flipped,
        folded_faces_before=int(folded_faces(garment.vertices, garment.faces).sum()),
        folded_faces_after=int(folded_faces(fitted.vertices, fitted.faces).sum()),
        cuda_graph=cuda_graph,
        iterations_seconds=seconds[1],
        targets=results,
        final_losses=losses,
        checks=fit_checks(fitted, depth_after, measured, flipped, symmetric),
    )


def _value(measure) -> float:
    return float("nan") if measure is None else float(measure.after)


def _error(measure) -> float:
    return float("inf") if measure is None else float(measure.error_cm)


@contextlib.contextmanager
def _torch_threads(count: int | None) -> Iterator[None]:
    """torch limited to ``count`` intra-op threads inside the block (None: unchanged).

    On the CPU the fit's tensors are small and Warp runs one thread; torch's extra threads only
    spin against other work, so on a loaded machine (batch workers) they made a t-shirt's
    iterations about twice as slow (figures in ``benchmarks/README.md``).
    """
    if count is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(count)
    try:
        yield
    finally:
        torch.set_num_threads(before)
