"""simcheck: drape every garment on the body with Newton and certify it READY or NOT READY.

``simcheck(body, garments)`` works on the plain dataclasses; ``simcheck_avatar(avatar.usda)``
reads them from an avatar folder, writes ``drape.usdc`` (sublayered strongest, so the avatar plays
the drape) and ``report.json`` beside it.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from tailor_warp.errors import InvalidMeshError, InvalidParameterError
from tailor_warp.mesh_arrays import checked_mesh
from tailor_warp.sim.drape import Cloth, DrapeSettings, drape
from tailor_warp.sim.fabrics import Fabric, checked_fabric, fabric_named
from tailor_warp.sim.intersections import layer_crossings
from tailor_warp.sim.mesh_checks import mesh_checks
from tailor_warp.sim.metrics import DrapeTiming, drape_checks
from tailor_warp.sim.report import Check, GarmentReport, SimReport
from tailor_warp.sim.thresholds import DEFAULT_THRESHOLDS, Thresholds
from tailor_warp.types import Body, Garment
from tailor_warp.waistband import interfaced_faces

log = logging.getLogger(__name__)

# a garment failing one of these is kept out of the drape: Newton's adjacency and solve assume
# them (a three-way edge, a zero-area triangle), so simulating would only add noise to the report
BLOCKING_CHECKS = ("non_manifold_edges", "degenerate_triangles")
DEFAULT_SETTINGS = DrapeSettings()


@dataclass
class SimResult:
    """The report plus what the drape produced, per simulated garment (by name)."""

    report: SimReport
    positions: dict[str, np.ndarray] = field(default_factory=dict)  # (T + 1, V, 3) float32
    vertex_strain: dict[str, np.ndarray] = field(default_factory=dict)  # (V,)
    fps: float = 60.0


def garment_pattern(garment: Garment) -> np.ndarray | None:
    """Each triangle's corners in the garment's sewing pattern (F, 3, 2) [m], None without one."""
    if garment.pattern_uv is None:
        return None
    return np.asarray(garment.pattern_uv, dtype=np.float64)[np.asarray(garment.uv_faces)]


def garment_fabric(garment: Garment, fabric: str | Fabric | None) -> Fabric:
    """The fabric to drape ``garment`` in: ``fabric`` when given, else the garment's own."""
    chosen = fabric if fabric is not None else (garment.fabric or "cotton")
    return checked_fabric(chosen) if isinstance(chosen, Fabric) else fabric_named(chosen)


def simcheck(
    body: Body,
    garments: list[Garment],
    *,
    fabric: str | Fabric | None = None,
    settings: DrapeSettings = DEFAULT_SETTINGS,
    thresholds: Thresholds = DEFAULT_THRESHOLDS,
    device: str | None = None,
    progress: bool = True,
    pose: str | None = None,
) -> SimResult:
    """Check, drape and measure every garment on ``body``; the report has one verdict per garment.

    ``pose`` (a name of ``tailor_warp.posing.POSES``) moves the body from rest into that pose
    during the drape (``tailor_warp.sim.pose``); the drape checks then read the posed state, and
    each garment also gets ``posed_skin_inside``, its own skin weights judged in that pose.
    """
    from tailor_warp.devices import resolve_device
    from tailor_warp.kernels import body_mesh, signed_distance

    if not garments:
        raise InvalidParameterError("simcheck needs at least one garment: the avatar has none")
    names = [g.name for g in garments]
    if len(set(names)) != len(names):
        raise InvalidParameterError(f"garment names must be unique: got {names}")
    if pose is not None and settings.arms_down:
        raise InvalidParameterError(f"simcheck was given both arms_down and pose {pose!r}: choose one body motion")
    if pose is not None:
        from tailor_warp.posing import named_pose

        named_pose(body.skeleton, pose)  # an unknown pose is bad input before anything heavy
    device = resolve_device(device)
    body_v, body_f = checked_mesh(body.vertices, body.faces, "body")
    # the checks' inside/outside comes from the winding number: the pseudo-normal sign the fit uses
    # is exact only on a surface without self-intersections, and Anny's is not one everywhere (a
    # point well outside, under the arm, can read as inside; tests/test_sim_avatar.py has one)
    body_bvh = body_mesh(body_v, body_f, device=device, sign="winding")

    def body_sdf(points: np.ndarray) -> np.ndarray:
        return signed_distance(points, body_bvh)

    reports: dict[str, GarmentReport] = {}
    cloths: list[Cloth] = []
    for g in garments:
        v, f = checked_mesh(g.vertices, g.faces, f"garment {g.name!r}")
        fab = garment_fabric(g, fabric)
        checks, _ = mesh_checks(v, f, thresholds, device)
        depth = max(float(-body_sdf(v).min()), 0.0)
        checks.append(Check("rest_penetration_depth", depth, thresholds.rest_penetration_depth, "m", note="deepest fitted vertex inside the body"))
        blocked = [c.name for c in checks if c.name in BLOCKING_CHECKS and not c.passed]
        if pose is not None:
            from tailor_warp.sim.pose import pose_check

            checks.append(pose_check(body, g, pose))
        reports[g.name] = GarmentReport(g.name, fab.name, len(v), checks, simulated=not blocked)
        if blocked:
            log.warning("garment %r is not simulated: %s failed", g.name, ", ".join(blocked))
        else:
            cloths.append(Cloth(g.name, v, f, fab, pattern=garment_pattern(g), interfaced=interfaced_faces(g)))

    drape_settings = {**settings.to_dict(), **({"pose": pose} if pose is not None else {})}
    result = SimResult(SimReport(list(reports.values()), drape_settings, thresholds.to_dict(), device, 0, 0.0), fps=settings.fps)
    if not cloths:
        return result
    body_frames = _arms_down_frames(body) if settings.arms_down else None
    if pose is not None:
        from tailor_warp.sim.pose import pose_sequence

        body_frames = pose_sequence(body, pose, settings.frames)
    run = drape(body_v, body_f, cloths, settings, device=device, body_frames=body_frames, progress=progress,
                static_motion=thresholds.static_motion, non_static_percent=thresholds.non_static_percent)
    # with a pose sequence the checks measure against the final pose, where the cloth came to rest
    final_body_v = body_frames(1.0) if body_frames is not None else body_v
    if body_frames is not None:
        body_bvh = body_mesh(final_body_v, body_f, device=device, sign="winding")
    for k, cloth in enumerate(cloths):
        checks, metrics, strain = drape_checks(
            run.positions[k], cloth.faces, cloth.rest_corners(), run.max_speed[k], run.kinetic_energy[k], run.masses[k],
            final_body_v, body_f, body_sdf, thresholds, DrapeTiming(run.settled_frame, settings.gravity_ramp_frames),
            settings.verify_frames, device, pattern_axes=cloth.pattern is not None,
        )
        if len(cloths) > 1 and np.isfinite(run.positions[k][-1]).all():
            # the garment's own self_intersections check does not see the other layers
            others = [(run.positions[j][-1], c.faces) for j, c in enumerate(cloths) if j != k]
            rest = [(c.vertices, c.faces) for j, c in enumerate(cloths) if j != k]
            metrics["rest_layer_crossings"] = layer_crossings(cloth.vertices, cloth.faces, rest, device)
            checks.append(Check("layer_crossings", layer_crossings(run.positions[k][-1], cloth.faces, others, device),
                                thresholds.layer_crossings, "edges", stage="drape", note="through the other garments"))
        report = reports[cloth.name]
        report.checks.extend(checks)
        report.metrics.update(metrics)
        result.positions[cloth.name] = run.positions[k]
        result.vertex_strain[cloth.name] = strain
    result.report = replace(result.report, frames=run.frames, seconds=run.seconds, stop_reason=run.stop_reason,
                            settled_frame=run.settled_frame)
    return result


def _arms_down_frames(body: Body):
    """The body's vertices at drape fraction s: the arms lower over the first half, then hold."""
    from tailor_warp.posing import arms_down_pose, pose_body

    def at(s: float) -> np.ndarray:
        return pose_body(body, arms_down_pose(body, amount=min(1.0, 2.0 * s)))

    return at


def simcheck_avatar(
    avatar_usda: str | Path,
    *,
    fabric: str | Fabric | None = None,
    settings: DrapeSettings = DEFAULT_SETTINGS,
    thresholds: Thresholds = DEFAULT_THRESHOLDS,
    device: str | None = None,
    progress: bool = True,
    write: bool = True,
    pose: str | None = None,
) -> SimResult:
    """:func:`simcheck` on the avatar at ``avatar_usda``; with ``write``, drape.usdc and report.json beside it."""
    from tailor_warp.report_file import update_report
    from tailor_warp.usd.body import read_body
    from tailor_warp.usd.drape import write_drape_layer
    from tailor_warp.usd.garment import read_garments
    from tailor_warp.usd.stage import open_stage

    avatar_usda = Path(avatar_usda)
    open_stage(avatar_usda)  # a clear error for a missing or unreadable file before anything heavy
    body = read_body(avatar_usda)
    garments = read_garments(avatar_usda)
    if not garments:
        raise InvalidMeshError(f"avatar {str(avatar_usda)!r} has no garments under /Avatar/Garments: add one with 'tailor fit --template NAME' first")
    result = simcheck(body, garments, fabric=fabric, settings=settings, thresholds=thresholds, device=device, progress=progress,
                      pose=pose)
    if write:
        if result.positions:
            write_drape_layer(avatar_usda, result.positions, result.vertex_strain, result.fps)
        report_path = avatar_usda.parent / "report.json"
        update_report(report_path, "simcheck", result.report.to_dict())
    return result
