"""Newton cloth drape: the body as a static collider, every garment as Newton cloth, gravity along -Y.

Two Newton cloth solvers are available. ``style3d`` (projective dynamics with a PCG global solve)
is the default because it converges on garment-length cloth at a cost a CPU can pay: a 40 x 40
(78 cm) cotton sheet hanging for 1 s stretches 0.05 % with 1 substep x 4 iterations. Its PCG
gets a coarse correction (``coarse_solve``): with Newton's Jacobi preconditioner alone, ten
iterations leave a garment's translation almost unsolved, so it falls or slides at a small
fraction of its real speed and a drape comes to a rest the physics would not. ``vbd``
(vertex block descent, Gauss-Seidel over colour groups) needs many sweeps on light, stiff cloth:
the same sheet creeps to 5-7 % at 10 substeps x 1 iteration, and a 1 cm t-shirt on the Anny body
stretched past 100 % in 0.5 s there, so a VBD drape certifies the solver's convergence rather than
the garment; use it with many more substeps (and on a GPU).

All garments of an avatar go into one Newton model, so layered garments (a shirt tucked under a
jacket) collide with each other as well as with themselves and the body. The simulation records
every frame's particle positions, speeds and kinetic energy; the checks (``metrics``) read them.
It stops early, and says so, when positions turn NaN or any particle passes the explosion
speed, because nothing after that point means anything. It also stops, by default, once every
garment has held static equilibrium (GarmentCode's rule) for ``settle_frames`` frames in a row,
with gravity at full strength for ``min_full_gravity_frames`` by then, and ``verify_frames`` more
frames have run: the ``static_equilibrium`` check is measured over those last frames, which the
stop rule did not choose. ``frames`` is then the most a drape runs, and ``Drape.settled_frame``
says where it came to rest, which is what a TD wants to know.

Each cloth rests on its sewing pattern (``Cloth.pattern``): Style3D gets it as ``panel_verts``,
VBD as its triangles' rest poses, both with flat bending rest, so a garment whose 3D shape is not
what its pattern sews moves, stretches or folds under gravity.

A drape can also sew (:class:`Sewing`, GarmentCode's way): cloths given as separate flat panels
around the body have their seams pulled closed at zero gravity first, then held closed while
gravity ramps up and the garment settles (``tailor_warp.sim.sew``).
"""

from __future__ import annotations

import contextlib
import gc
import logging
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from dataclasses import asdict, dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import warp as wp

from tailor_warp.errors import InvalidParameterError, check_range
from tailor_warp.progress import progress_bar
from tailor_warp.sim.fabrics import Fabric, newton_cloth_params
from tailor_warp.sim.thresholds import DEFAULT_THRESHOLDS
from tailor_warp.waistband import INTERFACING_STRETCH

if TYPE_CHECKING:
    from tailor_warp.sim.scene import SceneCache

log = logging.getLogger(__name__)

GRAVITY = 9.81  # m/s^2, along -Y
SOLVERS = ("style3d", "vbd")


@wp.kernel
def _scale_velocities(qd: wp.array(dtype=wp.vec3), factor: float):
    i = wp.tid()
    qd[i] = qd[i] * factor


@wp.kernel
def _gravity_of_frame(table: wp.array(dtype=wp.vec3), frame: wp.array(dtype=wp.int32), gravity: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    gravity[i] = table[wp.min(frame[0], table.shape[0] - 1)]


@wp.kernel
def _next_frame(frame: wp.array(dtype=wp.int32)):
    frame[0] = frame[0] + 1


@wp.kernel
def _add_to_groups(q: wp.array(dtype=wp.vec3), group: wp.array(dtype=wp.int32), sums: wp.array(dtype=wp.vec3)):
    i = wp.tid()
    g = group[i]
    if g >= 0:
        wp.atomic_add(sums, g, q[i])


@wp.kernel
def _pull_to_groups(q: wp.array(dtype=wp.vec3), qd: wp.array(dtype=wp.vec3), group: wp.array(dtype=wp.int32),
                    sums: wp.array(dtype=wp.vec3), inverse_counts: wp.array(dtype=float), pull: float, inverse_dt: float):
    i = wp.tid()
    g = group[i]
    if g >= 0:
        move = pull * (sums[g] * inverse_counts[g] - q[i])
        q[i] = q[i] + move
        qd[i] = qd[i] + move * inverse_dt  # a position-based move: the velocity carries it, so the solver does not undo it


@dataclass(frozen=True)
class DrapeSettings:
    """How the drape is simulated (every value is a solver argument). ``tailor bench sim`` prints
    what the defaults cost over the full 120 frames (figures in ``benchmarks/README.md``). A
    simcheck stops once settled and verified, after 55 frames at the earliest (``min_frames``)."""

    frames: int = 120  # at most 2 s at 60 fps: enough for a relaxed garment to fall onto the body and settle
    # settled: every garment has held static equilibrium this many frames in a row, after the
    # gravity ramp (a garment that has not started falling is trivially static). 10 frames is
    # 1/6 s: a garment still sliding moves > 0.3 mm per frame for far longer than that
    settle_frames: int = 10
    # settled also needs gravity at full strength for this many frames (0.5 s) after its ramp: a
    # garment that has only just started to feel its weight has not shown where it comes to rest
    min_full_gravity_frames: int = DEFAULT_THRESHOLDS.full_gravity_frames
    # after settling, the drape runs this many frames more, and the static_equilibrium and
    # kinetic_energy checks are measured over them: frames the stop rule did not choose
    verify_frames: int = 10
    # end the drape once settled and verified (the frames after would only repeat the rest
    # state); off, the drape runs all ``frames`` and still reports where it settled (the benchmark)
    stop_when_settled: bool = True
    fps: float = 60.0
    # Style3D: 2 substeps keep a falling particle's motion per step (<= 8 mm at 1 m/s) inside the
    # contact reach; 4 nonlinear iterations of 10 PCG iterations each, with the coarse correction,
    # move a garment on the body as a converged solve does (benchmarks/results/cpu-2026-12-24-d/).
    # VBD is Gauss-Seidel: on light, stiff cloth a few sweeps leave the long-wavelength sag
    # unconverged, which shows as stretch that grows while the garment hangs; smaller steps
    # converge far better per sweep than more sweeps per step (a 38 cm sheet hanging 1 s: 2x4
    # creeps past 15 %, 10x1 holds 3 %, 10x2 1 %), so with VBD use substeps >= 10, iterations 1-2.
    solver: str = "style3d"
    substeps: int = 2
    iterations: int = 4
    # Style3D only: PCG iterations of each nonlinear iteration's global solve (Newton's default)
    linear_iterations: int = 10
    # Style3D only: add each garment's translation to the PCG's Jacobi preconditioner
    # (``coarse_solve``); off, Newton's preconditioner alone leaves a garment hanging in the air
    coarse_correction: bool = True
    # gravity ramps from 0 to g over the first frames, as GarmentCode's zero-gravity start: a
    # garment fitted a few mm off the body then settles instead of dropping and bouncing
    gravity_ramp_frames: int = 15
    # air damping [1/s] on particle velocities: a quasi-static drape check wants the rest state,
    # and real cloth is strongly damped by air and its own friction
    air_damping: float = 3.0
    # scale of the fabrics' friction against the body: the settle's first pass drapes with 0, so a
    # garment slides to where the body's shape holds it (see tailor_warp.sim.settle)
    friction_scale: float = 1.0
    # collision radius of each particle [m]: a few mm, like a garment's thickness plus air; Newton's
    # 0.1 m default would hold the cloth a hand's width off the body
    particle_radius: float = 0.003
    # detection reach beyond the radius [m]: a particle falling at 1 m/s moves 8 mm per substep
    contact_gap: float = 0.005
    # body contact stiffness [N/m] and damping [N s/m]: stiff enough that a garment's weight
    # (~0.1-1 N/m^2 over a particle's few cm^2) compresses the contact by far under a millimetre
    contact_ke: float = 1.0e4
    contact_kd: float = 1.0e-2
    self_contact: bool = True
    # self-contact distance [m] (Style3D's collision radius; VBD's interaction margin), and VBD's
    # extra detection reach
    self_contact_margin: float = 0.003
    self_contact_gap: float = 0.002
    # VBD only: self-contact detection once per substep (before the solver's initial guess) or
    # twice (also after it, Newton's default); once halves the detection cost, and a substep's
    # motion of a few mm stays inside the query radius the truncation bounds assume
    self_contact_detections: int = 1
    # Style3D only: substeps between self-contact broad phases (BVH refit and candidate queries,
    # 45 % of the self-contact cost); the per-iteration contact forces still use current positions.
    # 2 = once per frame: in a drape a particle moves well under the 9 mm candidate reach per frame
    self_contact_interval: int = 2
    # stop when a particle moves faster than this [m/s]: falling 2 s reaches 20 m/s, nothing in a
    # drape on a standing body should come near it
    explosion_speed: float = 30.0
    # CUDA: after the first frame, record one frame's substeps as a CUDA graph and replay it.
    # Eager launching costs ~14 ms of Python per Style3D substep whatever the garment's size (on
    # an H100 a 10k-particle drape ran 34 ms a frame, half as fast as real time), and a frame's
    # work is the same every frame; the gravity ramp is a kernel in the graph that writes the
    # frame's gravity from a table on the device. Not used with a moving body
    # (``arms_down``: host-side refits), with an odd substep count (the graph would end on the
    # other state buffer) or when self-contact detection is not on the same substeps every frame.
    cuda_graph: bool = True
    # optional kinematic pose change of the body (A-pose -> arms down) over the first half of the
    # drape, driven by the skeleton; off by default because it costs a BVH refit per substep
    arms_down: bool = False

    def __post_init__(self) -> None:
        if self.solver not in SOLVERS:
            raise InvalidParameterError(f"drape solver {self.solver!r} is unknown: expected one of {', '.join(SOLVERS)}")
        check_range("drape setting", "frames", self.frames, 1, 100_000)
        check_range("drape setting", "fps", self.fps, 1.0, 10_000.0)
        check_range("drape setting", "substeps", self.substeps, 1, 1000)
        check_range("drape setting", "iterations", self.iterations, 1, 1000)
        check_range("drape setting", "linear_iterations", self.linear_iterations, 1, 10_000)
        check_range("drape setting", "particle_radius", self.particle_radius, 1e-4, 0.05)
        check_range("drape setting", "contact_gap", self.contact_gap, 0.0, 0.1)
        check_range("drape setting", "contact_ke", self.contact_ke, 1.0, 1e9)
        check_range("drape setting", "explosion_speed", self.explosion_speed, 0.1, 1e6)
        check_range("drape setting", "gravity_ramp_frames", self.gravity_ramp_frames, 0, 100_000)
        check_range("drape setting", "air_damping", self.air_damping, 0.0, 1e4)
        check_range("drape setting", "friction_scale", self.friction_scale, 0.0, 10.0)
        check_range("drape setting", "self_contact_detections", self.self_contact_detections, 1, 2)
        check_range("drape setting", "self_contact_interval", self.self_contact_interval, 1, 1000)
        check_range("drape setting", "settle_frames", self.settle_frames, 1, 100_000)
        check_range("drape setting", "min_full_gravity_frames", self.min_full_gravity_frames, 0, 100_000)
        check_range("drape setting", "verify_frames", self.verify_frames, 1, 100_000)
        integers = ("frames", "substeps", "iterations", "linear_iterations", "gravity_ramp_frames", "self_contact_detections", "self_contact_interval",
                    "settle_frames", "min_full_gravity_frames", "verify_frames")
        for name in integers:
            if int(getattr(self, name)) != getattr(self, name):
                raise InvalidParameterError(f"drape setting {name}={getattr(self, name)!r} must be a whole number")
        if self.frames < self.min_frames:
            raise InvalidParameterError(
                f"drape setting frames={self.frames} cannot certify a garment: settling needs {self.min_frames} frames at least "
                f"(gravity ramp {self.gravity_ramp_frames} + max(full gravity {self.min_full_gravity_frames}, static run "
                f"{self.settle_frames}) + verification {self.verify_frames}); give frames >= {self.min_frames}"
            )

    @property
    def min_frames(self) -> int:
        """The fewest frames in which a drape can settle and then be verified."""
        return self.gravity_ramp_frames + max(self.min_full_gravity_frames, self.settle_frames) + self.verify_frames

    def to_dict(self) -> dict[str, float | int | bool]:
        return asdict(self)


@dataclass
class Sewing:
    """Seams to sew before gravity: ``groups[i]`` numbers the sewn vertex particle ``i`` is a copy of
    (-1 where it is on no seam), over the particles of all cloths in order.

    For ``frames`` frames gravity is off and every substep moves each copy ``pull`` of the way to
    its group's mean, which closes a gap geometrically (``(1 - pull)`` per substep) while the
    cloth follows elastically and the body collides; after that each group is moved onto its mean
    every substep (the seam held closed) while the gravity ramp and the settle run as usual.
    """

    groups: np.ndarray  # (N,) int
    frames: int = 60
    pull: float = 0.1


@dataclass
class Cloth:
    """One garment to drape: its mesh in the body's frame, its fabric and its rest shape.

    ``pattern`` is each triangle's corners in its sewing pattern [m] (F, 3, 2): the rest metric the
    solvers pull toward, with flat bending rest, as a pattern-based cloth tool sees the garment.
    Without one (a mesh that has no pattern) each triangle rests in its own 3D shape
    (:func:`grain_frames`), which makes the given shape stress-free. ``interfaced`` marks the
    triangles of a waistband (:func:`tailor_warp.waistband.interfaced_faces`), whose membrane is
    stiffened to the interfacing's.
    """

    name: str
    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3)
    fabric: Fabric
    pattern: np.ndarray | None = None  # (F, 3, 2)
    interfaced: np.ndarray | None = None  # (F,) bool

    def rest_corners(self) -> np.ndarray:
        """The (F, 3, 2) rest coordinates of every triangle's corners."""
        return self.pattern if self.pattern is not None else grain_frames(self.vertices, self.faces)

    def membrane_scale(self) -> np.ndarray:
        """Per triangle (F,), the factor on the fabric's stretch and shear stiffness: an interfaced
        triangle is as stiff in stretch as :data:`~tailor_warp.waistband.INTERFACING_STRETCH`
        (or its fabric, if stiffer), and stiffer in shear by the same factor."""
        scale = np.ones(len(self.faces))
        if self.interfaced is not None:
            scale[np.asarray(self.interfaced, dtype=bool)] = max(INTERFACING_STRETCH / self.fabric.stretch, 1.0)
        return scale


@dataclass
class Drape:
    """What the simulation produced, per garment in the order given.

    ``positions[g]`` is (T + 1, V, 3) float32: frame 0 is the input shape, frame t is the state
    after t frames. ``max_speed`` and ``kinetic_energy`` are (T,) per garment. When the run was
    stopped (NaN or explosion), ``stopped_frame`` is the frame it stopped at and the arrays end there;
    a drape that stopped because it settled ends ``verify_frames`` after ``settled_frame``.
    """

    positions: list[np.ndarray]
    max_speed: list[np.ndarray]
    kinetic_energy: list[np.ndarray]
    masses: list[np.ndarray]
    fps: float
    seconds: float
    device: str
    stopped_frame: int | None = None
    stop_reason: str = ""
    settled_frame: int | None = None  # the frame static equilibrium had held settle_frames frames by
    warnings: list[str] = field(default_factory=list)

    @property
    def frames(self) -> int:
        return self.positions[0].shape[0] - 1 if self.positions else 0


def mean_edge_length(vertices: np.ndarray, faces: np.ndarray) -> float:
    """Mean length [m] of the mesh's triangle edges (each edge counted once per face it bounds)."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    lengths = np.linalg.norm(v[f] - v[np.roll(f, 1, axis=1)], axis=2)
    return float(lengths.mean())


def body_friction(cloths: list[Cloth], settings: DrapeSettings) -> float:
    """The Coulomb coefficient of every contact with the body: the cloths' mean (Newton takes one per
    model), times ``settings.friction_scale``."""
    return float(np.mean([c.fabric.friction for c in cloths])) * settings.friction_scale


def set_body_friction(model, friction: float) -> None:
    """Put ``friction`` on every contact of ``model`` with the body: the particles' side and the body's,
    its one shape (whose static coefficient is the same one: none is set)."""
    model.soft_contact_mu = friction
    model.shape_material_mu.fill_(friction)
    model.shape_material_mu_static.fill_(friction)


def build_model(body_vertices: np.ndarray, body_faces: np.ndarray, cloths: list[Cloth], settings: DrapeSettings, device: str):
    """The finalized Newton model: the body mesh on the static body (-1) and each cloth after it."""
    import newton

    builder = newton.ModelBuilder(up_axis=newton.Axis.Y)  # Newton's default is Z up; ours is Y
    if settings.solver == "style3d":
        newton.solvers.SolverStyle3D.register_custom_attributes(builder)
    friction = body_friction(cloths, settings)
    shape_cfg = newton.ModelBuilder.ShapeConfig(ke=settings.contact_ke, kd=settings.contact_kd, mu=friction)
    body_mesh = newton.Mesh(
        np.asarray(body_vertices, dtype=np.float32), np.asarray(body_faces, dtype=np.int32).ravel(), compute_inertia=False
    )
    builder.add_shape_mesh(-1, mesh=body_mesh, cfg=shape_cfg, label="body")
    for cloth in cloths:
        with warnings.catch_warnings():
            # mesh quality is checked (and reported) by mesh_checks before we get here
            warnings.simplefilter("ignore")
            if settings.solver == "style3d":
                _add_style3d_cloth(builder, cloth, settings)
                continue
            params = newton_cloth_params(cloth.fabric, mean_edge_length(cloth.vertices, cloth.faces))
            builder.add_cloth_mesh(
                pos=wp.vec3(0.0, 0.0, 0.0),
                rot=wp.quat_identity(),
                scale=1.0,
                vel=wp.vec3(0.0, 0.0, 0.0),
                vertices=np.asarray(cloth.vertices, dtype=np.float32),
                indices=np.asarray(cloth.faces, dtype=np.int32).ravel().tolist(),
                particle_radius=settings.particle_radius,
                label=cloth.name,
                **params,
            )
    if settings.solver == "vbd":
        builder.color(include_bending=True)  # VBD solves one colour group of particles at a time
    model = builder.finalize(device=device)
    # the particle side of the contact material; VBD averages it with the body shape's material
    model.soft_contact_ke = settings.contact_ke
    model.soft_contact_kd = settings.contact_kd
    set_body_friction(model, friction)
    if settings.solver == "vbd":
        _rest_on_patterns(model, cloths)
        _interfacing_on(model, cloths)
    return model, body_mesh


def rest_poses(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Newton's triangle rest data from 2D rest corners (F, 3, 2): inverse edge bases (F, 2, 2) and areas (F,).

    The basis is each rest triangle's first edge along x, its third corner above it (Newton's own
    convention for 3D rest triangles), so an elastic energy of ``[x1 - x0, x2 - x0] @ inv`` is
    zero exactly when the triangle has its pattern shape.
    """
    c = np.asarray(corners, dtype=np.float64)
    qp, rp = c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]
    length = np.linalg.norm(qp, axis=1)
    e1 = qp / length[:, None]
    along = np.einsum("ij,ij->i", rp, e1)
    up = np.abs(e1[:, 0] * rp[:, 1] - e1[:, 1] * rp[:, 0])
    basis = np.stack([np.stack([length, along], axis=1), np.stack([np.zeros_like(length), up], axis=1)], axis=1)
    return np.linalg.inv(basis), 0.5 * length * up


def _rest_on_patterns(model, cloths: list[Cloth]) -> None:
    """VBD's rest shapes from the cloths' patterns (``add_cloth_mesh`` takes them from the 3D
    positions), with flat bending rest, as Style3D gets them through ``panel_verts``."""
    if all(c.pattern is None for c in cloths):
        return  # every rest shape is already the 3D one add_cloth_mesh took
    poses, areas = zip(*(rest_poses(c.rest_corners()) for c in cloths))
    model.tri_poses.assign(np.concatenate(poses).astype(np.float32))
    model.tri_areas.assign(np.concatenate(areas).astype(np.float32))
    if model.edge_count and all(c.pattern is not None for c in cloths):
        model.edge_rest_angle.zero_()


def _interfacing_on(model, cloths: list[Cloth]) -> None:
    """VBD's membrane (its Lamé parameters, ``tri_materials``' first two columns) scaled per triangle
    by :meth:`Cloth.membrane_scale`, as Style3D gets it per triangle at the build."""
    scale = np.concatenate([c.membrane_scale() for c in cloths])
    if (scale == 1.0).all():
        return
    materials = model.tri_materials.numpy().copy()
    materials[:, :2] *= scale[:, None]
    model.tri_materials.assign(materials)


def grain_frames(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Each triangle flattened isometrically into its own 2D frame, u along the garment's grain.

    The rest shape of a mesh without a sewing pattern: each triangle's rest metric is its 3D
    shape; the u axis follows world Y projected into the triangle (the warp runs down a garment),
    falling back to X on horizontal triangles. Returns (F, 3, 2) corner coordinates.
    """
    p = np.asarray(vertices, dtype=np.float64)[faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    n = np.cross(e1, e2)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)
    up = np.where(np.abs(n[:, 1:2]) > 0.95, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    u = up - np.einsum("ij,ij->i", up, n)[:, None] * n
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(n, u)
    rel = p - p[:, :1]
    return np.stack([np.einsum("fkj,fj->fk", rel, u), np.einsum("fkj,fj->fk", rel, w)], axis=-1)


def _add_style3d_cloth(builder, cloth: Cloth, settings: DrapeSettings) -> None:
    """One garment as Style3D cloth: anisotropic (stretch, stretch, shear) membrane, bending B."""
    from newton.solvers import style3d

    faces = np.asarray(cloth.faces, dtype=np.int32)
    panel = np.asarray(cloth.rest_corners(), dtype=np.float64).reshape(-1, 2)
    fab = cloth.fabric
    membrane = [wp.vec3(fab.stretch * k, fab.stretch * k, fab.shear * k) for k in cloth.membrane_scale()]
    style3d.add_cloth_mesh(
        builder,
        pos=wp.vec3(0.0, 0.0, 0.0),
        rot=wp.quat_identity(),
        vel=wp.vec3(0.0, 0.0, 0.0),
        # arrays, not lists: add_cloth_mesh converts with np.array, and lists cost 0.3 s at 10k particles
        vertices=np.asarray(cloth.vertices, dtype=np.float32),
        indices=faces.ravel(),
        panel_verts=panel,
        panel_indices=np.arange(3 * len(faces)),
        density=fab.density,
        tri_aniso_ke=membrane,
        edge_aniso_ke=wp.vec3(fab.bend, fab.bend, fab.bend),
        tri_kd=fab.damping,
        particle_radius=settings.particle_radius,
        label=cloth.name,
    )


@contextlib.contextmanager
def _collector_paused() -> Iterator[None]:
    """Python's cyclic garbage collector off inside the block, as it was after.

    Newton sets a cloth model up through Python lists, millions of small objects that outlive the
    collector's young generations, so with it on the set-up keeps starting full collections, each
    walking the whole process heap: in a process holding torch, USD and Anny that was more than half
    of the set-up's time (``benchmarks/README.md``). Nothing in the set-up makes cycles that must go
    before it ends; they are collected once the block is left.
    """
    enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if enabled:
            gc.enable()


def _no_broad_phase(particle_q, particle_qd, dt: float) -> None:
    """Style3D's broad phase skipped: the contact candidates of the last detection stay in use."""


def _solver(model, settings: DrapeSettings, counts: list[int]):
    """The configured solver for ``model``, whose particles are the cloths' (``counts`` each, in order)."""
    import newton

    if settings.solver == "style3d":
        # Style3D prints its precompute timing on stdout; keep stdout for our --json output
        with contextlib.redirect_stdout(sys.stderr):
            solver = newton.solvers.SolverStyle3D(model, config=newton.solvers.SolverStyle3D.Config(
                iterations=settings.iterations, linear_iterations=settings.linear_iterations))
        if settings.self_contact:
            solver.collision.radius = settings.self_contact_margin
        else:  # Style3D applies the body contact through its collision handler too: keep it, without self-contact
            solver.collision.stiff_vf = solver.collision.stiff_ee = solver.collision.stiff_ef = 0.0
            solver.collision.frame_begin = _no_broad_phase  # no self-contact candidates to find
        if settings.coarse_correction:
            from tailor_warp.sim.coarse_solve import TwoLevelPcg

            garment = np.repeat(np.arange(len(counts)), counts)
            solver.linear_solver = TwoLevelPcg(solver, garment)
        return solver
    slot = newton.solvers.SolverVBD.CollisionSlot
    once = newton.solvers.SolverVBD.CollisionFrequencyType.PRE_INIT
    twice = newton.solvers.SolverVBD.CollisionFrequencyType.PRE_POST_INIT
    return newton.solvers.SolverVBD(
        model,
        iterations=settings.iterations,
        particle_enable_self_contact=settings.self_contact,
        particle_self_contact_margin=settings.self_contact_margin,
        particle_self_contact_gap=settings.self_contact_gap,
        collision_frequency_type={slot.SOFT_SELF_CONTACT: once if settings.self_contact_detections == 1 else twice},
    )


def _seam_closer(sewing: Sewing, dt: float, device: str) -> Callable[[wp.array, wp.array, float, bool], None]:
    """A function moving every sewn particle ``pull`` of the way to its group's mean, in place; with ``carry`` the
    velocities carry the move (sewing), without it the move is a pure projection (a seam held closed)."""
    groups = np.asarray(sewing.groups, dtype=np.int32)
    count = int(groups.max()) + 1 if (groups >= 0).any() else 0
    members = np.bincount(groups[groups >= 0], minlength=count).astype(np.float64)
    group = wp.array(groups, dtype=wp.int32, device=device)
    inverse = wp.array((1.0 / np.maximum(members, 1.0)).astype(np.float32), dtype=float, device=device)
    sums = wp.zeros(count, dtype=wp.vec3, device=device)

    def close(q: wp.array, qd: wp.array, pull: float, carry: bool) -> None:
        sums.zero_()
        wp.launch(_add_to_groups, len(groups), inputs=[q, group, sums], device=device)
        wp.launch(_pull_to_groups, len(groups), inputs=[q, qd, group, sums, inverse, float(pull), 1.0 / dt if carry else 0.0],
                  device=device)

    return close


def _can_replay_frames(settings: DrapeSettings, device: str, static_body: bool) -> bool:
    """Whether every frame launches the same work, so that one captured frame replays them all (see ``cuda_graph``)."""
    same_detections = not settings.self_contact or settings.substeps % settings.self_contact_interval == 0
    return (settings.cuda_graph and static_body and settings.substeps % 2 == 0 and same_detections
            and wp.get_device(device).is_cuda and wp.is_mempool_enabled(device))


def drape(
    body_vertices: np.ndarray,
    body_faces: np.ndarray,
    cloths: list[Cloth],
    settings: DrapeSettings = DrapeSettings(),
    device: str = "cpu",
    body_frames: Callable[[float], np.ndarray] | None = None,
    progress: bool = True,
    static_motion: float = DEFAULT_THRESHOLDS.static_motion,
    non_static_percent: float = DEFAULT_THRESHOLDS.non_static_percent,
    sewing: Sewing | None = None,
    models: SceneCache | None = None,
) -> Drape:
    """Simulate ``cloths`` falling onto the body for at most ``settings.frames`` frames.

    A frame is static when at most ``non_static_percent`` of every garment's vertices moved more
    than ``static_motion`` [m] in it (the thresholds of the ``static_equilibrium`` check).

    ``body_frames(s)``, when given, returns the body's vertices at drape fraction ``s`` in [0, 1]
    (a kinematic pose sequence); the collider's BVH is moved to them every substep. ``sewing``
    sews the cloths' seams first (its frames count in ``settings.frames``; the gravity ramp starts
    after them). ``models`` keeps the model built for a later drape of the same meshes
    (:class:`tailor_warp.sim.scene.SceneCache`), which then replaces its rest shapes in place.
    """
    import newton

    started = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught, _collector_paused():
        warnings.simplefilter("always")
        build = models.model_for if models is not None else build_model
        model, body_mesh = build(body_vertices, body_faces, cloths, settings, device)
        solver = _solver(model, settings, [len(c.vertices) for c in cloths])
    pipeline = newton.CollisionPipeline(model, soft_contact_gap=settings.contact_gap)
    contacts = pipeline.contacts()
    state0, state1, control = model.state(), model.state(), model.control()

    counts = [len(c.vertices) for c in cloths]
    offsets = np.concatenate([[0], np.cumsum(counts)])
    mass = model.particle_mass.numpy().astype(np.float64)
    positions = [np.empty((settings.frames + 1, n, 3), dtype=np.float32) for n in counts]
    speed = [np.zeros(settings.frames) for _ in cloths]
    energy = [np.zeros(settings.frames) for _ in cloths]
    q = state0.particle_q.numpy()
    for g in range(len(cloths)):
        positions[g][0] = q[offsets[g] : offsets[g + 1]]

    dt = 1.0 / settings.fps / settings.substeps
    gravity = np.array([0.0, -GRAVITY, 0.0])
    velocity_scale = float(np.exp(-settings.air_damping * dt))
    stopped, reason = None, ""
    settled, static_run = None, 0
    collision = solver.collision if settings.solver == "style3d" and settings.self_contact else None
    broad_phase = collision.frame_begin if collision is not None else None
    sew_frames = sewing.frames if sewing is not None else 0
    close_seams = _seam_closer(sewing, 1.0 / settings.fps / settings.substeps, device) if sewing is not None else None

    def simulate_frame(frame: int) -> None:
        nonlocal state0, state1
        if collision is not None:
            solver.rebuild_bvh(state0)  # Style3D refits its self-contact BVH per step; rebuild per frame
        for sub in range(settings.substeps):
            if collision is not None:
                # Style3D runs its broad phase at the start of every step; skip it between detections
                detect = (frame * settings.substeps + sub) % settings.self_contact_interval == 0
                collision.frame_begin = broad_phase if detect else _no_broad_phase
            if body_frames is not None:
                s = (frame * settings.substeps + sub + 1) / (settings.frames * settings.substeps)
                body_mesh.mesh.points.assign(np.asarray(body_frames(s), dtype=np.float32))
                body_mesh.mesh.refit()
            state0.clear_forces()
            pipeline.collide(state0, contacts)
            solver.step(state0, state1, control, contacts, dt)
            state0, state1 = state1, state0
            if close_seams is not None:
                close_seams(state0.particle_q, state0.particle_qd, sewing.pull if frame < sew_frames else 1.0, frame < sew_frames)
            if velocity_scale < 1.0:
                wp.launch(_scale_velocities, model.particle_count, inputs=[state0.particle_qd, velocity_scale], device=device)

    graph, use_graph = None, sewing is None and _can_replay_frames(settings, device, body_frames is None)
    ramp_end = sew_frames + settings.gravity_ramp_frames  # the first frame at full gravity
    # each frame's gravity up to the ramp's end (full gravity after it), as set_gravity stores it
    ramp = np.array([gravity * float(np.clip((frame - sew_frames + 1) / (settings.gravity_ramp_frames + 1), 0.0, 1.0))
                     for frame in range(ramp_end + 1)], dtype=np.float32)
    if use_graph:
        # the replayed frame sets its own gravity: both solvers read model.gravity in their step
        # kernels and keep nothing derived from it, so writing it in place needs no notification
        ramp_table = wp.array(ramp, dtype=wp.vec3, device=device)
        graph_frame = wp.array([1], dtype=wp.int32, device=device)  # the frame the next replay simulates

        def replayed_frame(frame: int) -> None:
            wp.launch(_gravity_of_frame, model.gravity.shape[0], inputs=[ramp_table, graph_frame, model.gravity], device=device)
            simulate_frame(frame)
            wp.launch(_next_frame, 1, inputs=[graph_frame], device=device)

    with progress_bar("drape frames", settings.frames, enabled=progress) as advance:
        for frame in range(settings.frames):
            if use_graph and frame > 0:  # the first frame runs eagerly: the solver sets itself up in it
                if graph is None:
                    with wp.ScopedCapture(device=device) as capture:  # records the frame, runs nothing
                        replayed_frame(frame)
                    graph = capture.graph
                wp.capture_launch(graph)
            else:
                if frame <= ramp_end:
                    model.set_gravity(ramp[frame])
                    solver.notify_model_changed(newton.ModelFlags.MODEL_PROPERTIES)
                simulate_frame(frame)
            q = state0.particle_q.numpy()
            qd = state0.particle_qd.numpy().astype(np.float64)
            v2 = np.einsum("ij,ij->i", qd, qd)
            for g in range(len(cloths)):
                sl = slice(offsets[g], offsets[g + 1])
                positions[g][frame + 1] = q[sl]
                speed[g][frame] = np.sqrt(v2[sl].max()) if np.isfinite(v2[sl]).all() else np.inf
                energy[g][frame] = 0.5 * float(mass[sl] @ v2[sl])
            advance()
            moving = max(np.mean(np.linalg.norm(p[frame + 1] - p[frame], axis=1) > static_motion) for p in positions)
            static_run = static_run + 1 if frame >= ramp_end and 100.0 * moving <= non_static_percent else 0
            full_gravity = frame + 1 - ramp_end
            if settled is None and static_run >= settings.settle_frames and full_gravity >= settings.min_full_gravity_frames:
                settled = frame + 1
            top = max(s[frame] for s in speed)
            if not np.isfinite(q).all() or not np.isfinite(top):
                stopped, reason = frame + 1, f"particle positions became NaN or infinite at frame {frame + 1}"
            elif top > settings.explosion_speed:
                stopped, reason = frame + 1, f"a particle reached {top:.3g} m/s at frame {frame + 1} (explosion bound {settings.explosion_speed:g} m/s)"
            if stopped is not None:
                log.warning("drape stopped: %s", reason)
            verified = settled is not None and frame + 1 >= settled + settings.verify_frames
            if stopped is not None or (verified and settings.stop_when_settled):
                positions = [p[: frame + 2] for p in positions]
                speed = [s[: frame + 1] for s in speed]
                energy = [e[: frame + 1] for e in energy]
                break
    wp.synchronize_device(device)
    return Drape(
        positions=positions,
        max_speed=speed,
        kinetic_energy=energy,
        masses=[mass[offsets[g] : offsets[g + 1]] for g in range(len(cloths))],
        fps=settings.fps,
        seconds=time.perf_counter() - started,
        device=device,
        stopped_frame=stopped,
        stop_reason=reason,
        settled_frame=settled,
        warnings=sorted({str(w.message) for w in caught}),
    )
