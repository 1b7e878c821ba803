"""``tailor bench njf``: one garment-fitting step, the Warp kernels against an honest torch reference.

A step is the NJF Poisson solve, area-weighted surface sampling, the five losses (collision,
blocking cylinders, mirror symmetry, uniform Laplacian, normal consistency) with the paper's
weights, forward and backward, and an Adam update of the Jacobians. The garment is an open
skirt-like tube of about the requested vertex count; the body is a synthetic closed capsule of
14,002 vertices at body scale (a torso 1.74 m tall), which the skirt's elliptical waist cuts into.

The reference (:mod:`tailor_warp.bench.njf_reference`) is the same step in torch on the same
device: on the CPU with a KD-tree (scipy's cKDTree) for the Chamfer neighbours and libigl's AABB
tree, built once per body, for the closest points; on CUDA with chunked brute-force neighbours and
a certified candidate prefilter for the closest points, both in torch on the GPU. Both sides share
the same prefactored Poisson solve (cholespy on the CPU, the dense inverse on CUDA). Fairness: same samples count, terms, weights and optimizer, warm-up
steps excluded (kernel compilation, first factor use), one thread for torch, libigl, scipy and Warp
(Warp's CPU backend is single-threaded), medians over the timed steps.

Rows (one JSON object each): per size, one row per side (``side`` warp or reference) with the
per-part milliseconds of an instrumented step (each term's forward; ``backward_ms`` the whole
backward pass to the Jacobians; CPU time on the CPU, synchronized wall time on CUDA),
``step_ms`` and ``cpu_ms`` (wall and ``time.process_time``) of an uninstrumented step, and on
CUDA ``kernel_ms`` (the profiler's kernel time in one step), ``kernels`` and ``kernel_share``;
then one ``side: ratio`` row, reference over Warp, per key. ``--solvers`` instead times the
Poisson solver candidates.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import tempfile
import time
from collections import defaultdict

import numpy as np

BODY_COUNT = (100, 140)  # capsule sections: 14,002 vertices
WEIGHTS = {"collision": 5e5, "blocking": 1e5, "symmetry": 5e5, "laplacian": 2e4, "normal": 2e4}
# the timed parts of a step; the two vertex regularizers are timed together
PART = {"collision": "collision", "blocking": "blocking", "symmetry": "symmetry", "laplacian": "regularisers", "normal": "regularisers"}
PARTS = ("solve", "sampling", "collision", "blocking", "symmetry", "regularisers", "backward", "adam")
EPS = 0.005
LR = 0.002
CG_TOLERANCE = 1e-8  # relative residual; a direct solve is at ~1e-15
CG_MAX_ITERATIONS = 5000
CG_MAX_VERTICES = 12_000


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--vertices", default="2500,10000,40000", help="garment sizes, comma-separated (default: %(default)s)")
    parser.add_argument("--samples", type=int, default=50_000, help="surface samples per step (default: %(default)s)")
    parser.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: %(default)s)")
    parser.add_argument("--steps", type=int, default=3, help="timed steps per size (default: %(default)s)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed steps first (default: %(default)s)")
    parser.add_argument("--terms", default=",".join(WEIGHTS), help="loss terms in the step (default: %(default)s)")
    parser.add_argument("--no-reference", action="store_true", help="time the Warp step only")
    parser.add_argument("--solvers", action="store_true", help="time the Poisson solver candidates instead")


def skirt(n_vertices: int) -> tuple[np.ndarray, np.ndarray]:
    """An open tube from the waist (y = 1.05 m) to above the knee (y = 0.55 m), flaring, elliptic."""
    rings = max(int(round(np.sqrt(n_vertices / 3.0))), 2)
    segments = max(n_vertices // rings, 3)
    angle = np.linspace(0.0, 2.0 * np.pi, segments, endpoint=False)
    s = np.linspace(0.0, 1.0, rings)
    y = 1.05 - 0.5 * s
    grow = 1.0 + 0.6 * s
    x = np.outer(grow * 0.19, np.cos(angle))
    z = np.outer(grow * 0.15, np.sin(angle))
    v = np.stack([x.ravel(), np.repeat(y, segments), z.ravel()], axis=1)
    r, k = np.meshgrid(np.arange(rings - 1), np.arange(segments), indexing="ij")
    a = (r * segments + k).ravel()
    b = (r * segments + (k + 1) % segments).ravel()
    faces = np.concatenate([np.stack([a, b, a + segments], 1), np.stack([b, b + segments, a + segments], 1)])
    return v, faces


def body(count: tuple[int, int] = BODY_COUNT) -> tuple[np.ndarray, np.ndarray]:
    """The capsule body, ``count`` its (sections, segments); the default has 14,002 vertices."""
    import trimesh

    capsule = trimesh.creation.capsule(height=1.4, radius=0.17, count=list(count))
    v = np.asarray(capsule.vertices)[:, [1, 2, 0]] + [0.0, 0.87, 0.0]  # along Y, feet on y = 0
    return v, np.asarray(capsule.faces)  # a cyclic axis permutation keeps the outward orientation


def blocking_cylinders():
    from tailor_warp import kernels

    # the legs, capped at the hips and open downwards: skirt samples there are pulled back up
    return kernels.cylinders([[0.1, 0.8, 0.0], [-0.1, 0.8, 0.0]], [[0.0, -1.0, 0.0]] * 2, [0.07, 0.07])


def measure(args: argparse.Namespace) -> list[dict]:
    os.environ.setdefault("IGL_NUM_THREADS", "1")  # read once, at libigl's first parallel loop
    import torch
    import warp as wp

    from tailor_warp.bench.njf_reference import ReferenceStep
    from tailor_warp.devices import resolve_device
    from tailor_warp.errors import InvalidParameterError, unknown_name_error

    wp.config.log_level = wp.LOG_WARNING  # keep the start-up banner and module loads out of --json
    torch.set_num_threads(1)
    device = resolve_device(args.device)
    try:
        sizes = [int(s) for s in str(args.vertices).split(",")]
    except ValueError:
        raise InvalidParameterError(f"--vertices {args.vertices!r} is not a list of integers: expected e.g. 2500,10000,40000") from None
    if any(s < 16 for s in sizes) or args.samples < 1 or args.steps < 1 or args.warmup < 0:
        raise InvalidParameterError("--vertices must be >= 16 each, --samples and --steps >= 1, --warmup >= 0")
    terms = [t for t in str(args.terms).split(",") if t]
    unknown = [t for t in terms if t not in WEIGHTS]
    if unknown or not terms:
        raise unknown_name_error("loss term", (unknown or [""])[0], WEIGHTS)
    if args.solvers:
        return [_time_solvers(n, device) for n in sizes]
    bv, bf = body()
    rows = []
    for n in sizes:
        gv, gf = skirt(n)
        sides = {"warp": WarpStep(gv, gf, bv, bf, blocking_cylinders(), device, EPS)}
        if not args.no_reference:
            sides["reference"] = ReferenceStep(gv, gf, bv, bf, blocking_cylinders(), device, EPS)
        common = {"vertices": len(gv), "faces": len(gf), "body_vertices": len(bv), "samples": args.samples, "device": device,
                  "threads": 1, "terms": ",".join(terms)}
        timed = {name: time_side(side, args.samples, terms, args.warmup, args.steps) for name, side in sides.items()}
        for name, figures in timed.items():
            rows.append({**common, "side": name, "search": getattr(sides[name], "search", "warp"), **figures})
        if "reference" in timed:
            ratio = {k: timed["reference"][k] / v for k, v in timed["warp"].items() if k.endswith("_ms") and v > 0 and k in timed["reference"]}
            rows.append({**common, "side": "ratio", **{k: round(v, 2) for k, v in ratio.items()}})
    return rows


class WarpStep:
    """The Warp side of one step: the kernels of :mod:`tailor_warp.kernels`, as the fit calls them."""

    search = "warp"

    def __init__(self, gv, gf, bv, bf, cylinders, device: str, eps: float) -> None:
        import torch
        import trimesh

        from tailor_warp import kernels as K

        self.K, self.eps, self.cylinders = K, eps, cylinders
        self.system = K.poisson_system(gv, gf, device, torch.float32)
        self.topology = K.surface_topology(gv, gf, device)
        self.body = K.body_mesh(bv, bf, device)
        self.template = torch.as_tensor(gv, dtype=torch.float32, device=device)
        extent = np.abs(gv).max(0)
        self.box = 1.5 * np.stack([-extent, extent])  # as the fit does: no read-back of the points per step
        self.grid = K.mirror_grid(device)  # as the fit does: one mirror grid, rebuilt each step, cells from the area
        self.area = float(trimesh.triangles.area(gv[gf]).sum())
        self.capturable = self.system.capturable

    def initial_jacobians(self):
        return self.K.jacobians_from_vertices(self.system, self.template)

    def vertices(self, jac):
        return self.K.vertices_from_jacobians(self.system, jac)

    def sample(self, v, n: int, seed: int):
        return self.K.sample_surface(v, self.topology.faces, n, seed=seed)[0]

    def losses(self, v, points) -> dict:
        K = self.K
        return {
            "collision": lambda: K.collision_loss(points, self.body, self.eps),
            "blocking": lambda: K.blocking_loss(points, self.cylinders),
            "symmetry": lambda: K.symmetry_loss(points, bounds=self.box, grid=self.grid, area=self.area),
            "laplacian": lambda: K.laplacian_loss(v, self.topology, "uniform"),
            "normal": lambda: K.normal_consistency_loss(v, self.topology),
        }


class _Clock:
    """Milliseconds per part of a step: CPU time (``time.process_time``) on the CPU, where other
    processes' load inflates wall time, and wall time on CUDA with each part synchronized."""

    def __init__(self, cuda: bool) -> None:
        self.cuda, self.ms = cuda, defaultdict(float)
        self.now = time.perf_counter if cuda else time.process_time

    @contextlib.contextmanager
    def __call__(self, part: str):
        import torch

        if self.cuda:
            torch.cuda.synchronize()
        start = self.now()
        yield
        if self.cuda:
            torch.cuda.synchronize()
        self.ms[part] += 1000.0 * (self.now() - start)


def _untimed(part: str):
    return contextlib.nullcontext()


def run_step(side, jac, optimizer, samples: int, terms: list[str], seed: int, clock=_untimed) -> None:
    """One fitting step of ``side`` (a WarpStep or a ReferenceStep), each part under ``clock``."""
    with clock("solve"):
        v = side.vertices(jac)
    with clock("sampling"):
        points = side.sample(v, samples, seed)
    losses = side.losses(v, points)
    loss = 0.0
    for name in terms:
        with clock(PART[name]):
            loss = loss + WEIGHTS[name] * losses[name]()
    with clock("backward"):
        optimizer.zero_grad()
        loss.backward()
    with clock("adam"):
        optimizer.step()


def time_side(side, samples: int, terms: list[str], warmup: int, steps: int) -> dict:
    """Per-part and whole-step figures of ``side`` (see the module docstring), medians over ``steps``."""
    import torch
    from rich.progress import track

    cuda = side.template.is_cuda
    jac = side.initial_jacobians().detach().clone().requires_grad_()
    optimizer = torch.optim.Adam([jac], lr=LR)
    for i in range(warmup):
        run_step(side, jac, optimizer, samples, terms, seed=i)
    wall, cpu, parts = [], [], defaultdict(list)
    for i in track(range(steps), description=f"timing {type(side).__name__}", transient=True):
        if cuda:
            torch.cuda.synchronize()
        start, start_cpu = time.perf_counter(), time.process_time()
        with torch.cuda.nvtx.range("njf step") if cuda else contextlib.nullcontext():  # for profilers
            run_step(side, jac, optimizer, samples, terms, seed=warmup + i)
        if cuda:
            torch.cuda.synchronize()
        wall.append(1000.0 * (time.perf_counter() - start))
        cpu.append(1000.0 * (time.process_time() - start_cpu))
        clock = _Clock(cuda)
        run_step(side, jac, optimizer, samples, terms, seed=warmup + steps + i, clock=clock)
        for part in PARTS:
            parts[part].append(clock.ms[part])
        parts["total"].append(sum(clock.ms.values()))
    out = {f"{part}_ms": round(float(np.median(ms)), 3) for part, ms in parts.items() if any(ms)}
    out |= {"step_ms": round(float(np.median(wall)), 3), "cpu_ms": round(float(np.median(cpu)), 3)}
    if cuda:
        out |= _kernel_figures(lambda: run_step(side, jac, optimizer, samples, terms, seed=warmup + 2 * steps), out["step_ms"])
    if cuda and getattr(side, "capturable", False):
        out |= _graph_figures(side, samples, terms, steps)
    return out


def _graph_figures(side, samples: int, terms: list[str], steps: int) -> dict:
    """The same step replayed from a CUDA graph, as the fit runs it (:mod:`tailor_warp.fit.graph`):
    ``graph_step_ms`` (median wall time of one replay) and ``graph_kernel_ms``, ``graph_kernels`` and
    ``graph_kernel_share`` of one replay."""
    import torch

    from tailor_warp.fit.graph import WARMUP_ITERATIONS, graph_steps

    jac = side.initial_jacobians().detach().clone().requires_grad_()
    optimizer = torch.optim.Adam([jac], lr=LR, capturable=True)

    def step(counter):
        run_step(side, jac, optimizer, samples, terms, seed=counter)
        return {}

    replays = graph_steps(step, WARMUP_ITERATIONS + steps + 1, str(side.template.device))
    for _ in range(WARMUP_ITERATIONS):
        next(replays)
    wall = []
    for _ in range(steps):
        torch.cuda.synchronize()
        start = time.perf_counter()
        next(replays)
        torch.cuda.synchronize()
        wall.append(1000.0 * (time.perf_counter() - start))
    step_ms = float(np.median(wall))
    kernels = _kernel_figures(lambda: next(replays), step_ms)
    return {"graph_step_ms": round(step_ms, 3), **{f"graph_{k}": v for k, v in kernels.items()}}


def _kernel_figures(step, step_ms: float) -> dict:
    """``kernel_ms`` (summed GPU kernel time of one step, from torch's profiler, whose CUPTI trace
    records Warp's launches beside torch's), ``kernels`` (their count) and ``kernel_share`` of ``step_ms``."""
    import torch
    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU, ProfilerActivity.CUDA]) as prof:
        step()
        torch.cuda.synchronize()
    with tempfile.TemporaryDirectory() as folder:
        path = os.path.join(folder, "trace.json")
        prof.export_chrome_trace(path)
        with open(path) as f:
            events = json.load(f).get("traceEvents", [])
    kernels = [e for e in events if e.get("cat") == "kernel"]
    kernel_ms = sum(float(e.get("dur", 0.0)) for e in kernels) / 1000.0
    return {"kernel_ms": round(kernel_ms, 3), "kernels": len(kernels), "kernel_share": round(kernel_ms / step_ms, 3) if step_ms > 0 else None}

def _time_solvers(n_vertices: int, device: str) -> dict:
    """Factor and solve times of the Poisson candidates on the skirt of ``n_vertices``.

    Each solves the 3 right-hand sides of the next iteration (the current ones perturbed as one
    Adam step would); ``*_error`` is the largest vertex error against cholespy's float64 solve,
    relative to the garment's size. On ``device``: cholespy's float64 and float32 factors and the
    dense inverse in float64 and float32 (up to ``DENSE_SOLVE_MAX_VERTICES``, see
    ``kernels/njf.py``); on the CPU also SuperLU and CG, scipy's, Jacobi-preconditioned,
    warm-started from the current iteration's solution, to a relative residual of
    ``CG_TOLERANCE``, on meshes of up to ``CG_MAX_VERTICES``.
    """
    import cholespy
    import scipy.sparse.linalg as spla
    import torch

    from tailor_warp.kernels import njf_operators
    from tailor_warp.kernels.njf import DENSE_SOLVE_MAX_VERTICES, _dense_inverse

    gv, gf = skirt(n_vertices)
    ops = njf_operators(gv, gf)
    a = ops.reduced_laplacian().tocoo()
    n = a.shape[0]
    rng = np.random.default_rng(0)
    b = a @ (gv[ops.free] + rng.normal(scale=0.01, size=(n, 3)))
    b_next = b + 0.002 * np.abs(b).mean() * rng.normal(size=b.shape)
    size = float(np.ptp(gv, axis=0).max())
    row: dict = {"vertices": len(gv), "device": device}
    tdev = torch.device(device)
    rows, cols = (torch.as_tensor(x, dtype=torch.int32, device=tdev) for x in (a.row, a.col))

    exact = None
    for name, solver, dtype in (("cholespy", cholespy.CholeskySolverD, torch.float64), ("cholespy_f32", cholespy.CholeskySolverF, torch.float32)):
        start = time.perf_counter()
        chol = solver(n, rows, cols, torch.as_tensor(a.data, dtype=dtype, device=tdev), cholespy.MatrixType.COO)
        row[f"{name}_factor_ms"] = 1000 * (time.perf_counter() - start)
        bt, xt = torch.as_tensor(b_next, dtype=dtype, device=tdev), torch.empty(n, 3, dtype=dtype, device=tdev)
        row[f"{name}_solve_ms"] = _best_ms(lambda chol=chol, bt=bt, xt=xt: chol.solve(bt, xt), cuda=tdev.type == "cuda")
        if exact is None:
            exact = xt.double().cpu().numpy().copy()
        else:
            row[f"{name}_error"] = float(np.abs(xt.double().cpu().numpy() - exact).max() / size)
    if n <= DENSE_SOLVE_MAX_VERTICES:
        start = time.perf_counter()
        inverse = _dense_inverse(a, tdev)
        if tdev.type == "cuda":
            torch.cuda.synchronize()
        row["dense_factor_ms"] = 1000 * (time.perf_counter() - start)
        for name, dtype in (("dense", torch.float64), ("dense_f32", torch.float32)):
            m, bt = inverse.to(dtype), torch.as_tensor(b_next, dtype=dtype, device=tdev)
            row[f"{name}_solve_ms"] = _best_ms(lambda m=m, bt=bt: m @ bt, cuda=tdev.type == "cuda")
            row[f"{name}_error"] = float(np.abs((m @ bt).double().cpu().numpy() - exact).max() / size)
            del m
        del inverse
    if tdev.type != "cpu":
        return row

    start = time.perf_counter()
    lu = spla.splu(a.tocsc(), permc_spec="MMD_AT_PLUS_A")  # a symmetric ordering for a symmetric matrix
    row["superlu_factor_ms"] = 1000 * (time.perf_counter() - start)
    row["superlu_solve_ms"] = _best_ms(lambda: lu.solve(b_next))
    row["superlu_error"] = float(np.abs(lu.solve(b_next) - exact).max() / size)

    if n_vertices > CG_MAX_VERTICES:
        return row  # CG takes minutes per solve beyond this size (2 minutes at 40k vertices)
    csr = a.tocsr()
    inverse_diagonal = 1.0 / csr.diagonal()
    jacobi = spla.LinearOperator((n, n), matvec=lambda x: inverse_diagonal * x)
    x_prev = lu.solve(b)
    iterations = [0]

    def cg():
        out = np.empty_like(b_next)
        for c in range(3):
            out[:, c], _ = spla.cg(csr, b_next[:, c], x0=x_prev[:, c], rtol=CG_TOLERANCE, maxiter=CG_MAX_ITERATIONS, M=jacobi,
                                   callback=lambda _: iterations.__setitem__(0, iterations[0] + 1))
        return out

    row["cg_warm_solve_ms"] = _best_ms(cg, repeats=1)
    row["cg_iterations"] = iterations[0]
    row["cg_error"] = float(np.abs(cg() - exact).max() / size)
    return row


def _best_ms(fn, repeats: int = 3, cuda: bool = False) -> float:
    import torch

    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        if cuda:
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return 1000 * min(times)
