"""``tailor bench njf``: one garment-fitting step with the Warp kernels against the same step in torch.

A step is the NJF Poisson solve, surface sampling, the five losses (collision, blocking cylinders,
symmetry, uniform Laplacian, normal consistency) forward and backward, and an Adam update of the
Jacobians, with the paper's loss weights. The garment is an open skirt-like tube of about the
requested vertex count; the body is a synthetic closed capsule of 14,002 vertices at body scale
(a torso 1.74 m tall), which the skirt's elliptical waist cuts into.

The reference is the same step written the way the NJF code family and a competent torch user
would: torch sparse matrices for G and the Laplacian, the *same* prefactored cholespy solver
wrapped as an autograd function, ``torch.multinomial`` sampling, ``igl.signed_distance`` (fast
pseudo-normal sign, as Warp's on a closed body) for closest points, and chunked ``torch.cdist``
for the Chamfer nearest neighbours, computing one direction and doubling it exactly as the Warp
kernel does (the two directions are equal), so the two sides compute the same loss. Fairness: same solver and factor, same sample count and loss terms,
warm-up steps excluded (kernel compilation, first factor use), one thread for torch, libigl and
Warp (Warp's CPU backend is single-threaded), timings are the median over the timed steps.
``--solvers`` instead times the candidate Poisson solvers (see benchmarks/README.md).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import time

import numpy as np

BODY_COUNT = (100, 140)  # capsule sections: 14,002 vertices
WEIGHTS = {"collision": 5e5, "blocking": 1e5, "symmetry": 5e5, "laplacian": 2e4, "normal": 2e4}
EPS = 0.005
CG_TOLERANCE = 1e-8  # relative residual; a direct solve is at ~1e-15
CG_MAX_ITERATIONS = 2000
CG_MAX_VERTICES = 12_000
CDIST_ROWS = 2048  # rows of one torch.cdist chunk: 2048 x 50k floats = 400 MB


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--vertices", default="2500,10000,40000", help="garment sizes, comma-separated (default: %(default)s)")
    parser.add_argument("--samples", type=int, default=50_000, help="surface samples per step (default: %(default)s)")
    parser.add_argument("--device", default="cpu", help="cpu, cuda or cuda:N (default: %(default)s)")
    parser.add_argument("--steps", type=int, default=3, help="timed steps per size (default: %(default)s)")
    parser.add_argument("--warmup", type=int, default=1, help="untimed steps first (default: %(default)s)")
    parser.add_argument("--terms", default=",".join(WEIGHTS), help="loss terms in the step (default: %(default)s)")
    parser.add_argument("--no-reference", action="store_true", help="time the Warp step only (for GPU runs)")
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


def body() -> tuple[np.ndarray, np.ndarray]:
    import trimesh

    capsule = trimesh.creation.capsule(height=1.4, radius=0.17, count=list(BODY_COUNT))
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
        return [_time_solvers(n) for n in sizes]
    bv, bf = body()
    rows = []
    for n in sizes:
        gv, gf = skirt(n)
        warp_ms = _median_ms(_warp_step(gv, gf, bv, bf, args.samples, device, terms), args.warmup, args.steps)
        row = {"vertices": len(gv), "samples": args.samples, "device": device, "warp_ms_per_step": warp_ms}
        if not args.no_reference:
            ref_ms = _median_ms(_reference_step(gv, gf, bv, bf, args.samples, device, terms), args.warmup, args.steps)
            row |= {"reference_ms_per_step": ref_ms, "speedup": ref_ms / warp_ms}
        row |= {"faces": len(gf), "body_vertices": len(bv), "threads": 1, "terms": ",".join(terms)}
        rows.append(row)
    return rows


def _median_ms(step, warmup: int, steps: int) -> float:
    import torch
    from rich.progress import track

    for i in range(warmup):
        step(i)
    times = []
    cuda = torch.cuda.is_available()
    for i in track(range(steps), description="timing steps", transient=True):
        if cuda:
            torch.cuda.synchronize()
        start = time.perf_counter()
        with torch.cuda.nvtx.range("njf step") if cuda else contextlib.nullcontext():  # for profilers
            step(warmup + i)
        if cuda:
            torch.cuda.synchronize()
        times.append(time.perf_counter() - start)
    return 1000.0 * float(np.median(times))


def _warp_step(gv, gf, bv, bf, samples: int, device: str, chosen: list[str]):
    import torch

    from tailor_warp import kernels as K

    system = K.poisson_system(gv, gf, device, torch.float32)
    topology = K.surface_topology(gv, gf, device)
    body_mesh = K.body_mesh(bv, bf, device)
    cyl = blocking_cylinders()
    jac = K.jacobians_from_vertices(system, torch.as_tensor(gv, dtype=torch.float32, device=device)).requires_grad_()
    optimizer = torch.optim.Adam([jac], lr=0.002)
    extent = np.abs(gv).max(0)
    box = 1.5 * np.stack([-extent, extent])  # as the fit does: no read-back of the points per step

    def step(it: int) -> None:
        v = K.vertices_from_jacobians(system, jac)
        points = K.sample_surface(v, topology.faces, samples, seed=it)[0]
        terms = {
            "collision": lambda: K.collision_loss(points, body_mesh, EPS),
            "blocking": lambda: K.blocking_loss(points, cyl),
            "symmetry": lambda: K.symmetry_loss(points, bounds=box),
            "laplacian": lambda: K.laplacian_loss(v, topology, "uniform"),
            "normal": lambda: K.normal_consistency_loss(v, topology),
        }
        loss = sum(WEIGHTS[name] * terms[name]() for name in chosen)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    return step


def _reference_step(gv, gf, bv, bf, samples: int, device: str, chosen: list[str]):
    """The same step in plain torch + libigl, sharing only the prefactored cholespy solver."""
    import igl
    import scipy.sparse as sp
    import torch

    from tailor_warp import kernels as K

    tdev = torch.device(device)
    system = K.poisson_system(gv, gf, device, torch.float32)  # the same factor
    nf = len(gf)
    # igl.grad rows are [all x; all y; all z]; NJF reorders them per face: row 3f + d
    g = igl.grad(gv, gf).tocoo()
    face, axis = g.row % nf, g.row // nf
    g = sp.csr_matrix((g.data, (3 * face + axis, g.col)), shape=(3 * nf, len(gv)))
    mass = np.repeat(igl.doublearea(gv, gf) / 2.0, 3)
    rhs_op = _torch_sparse(g.T @ sp.diags(mass), tdev)  # V x 3F
    grad_op = _torch_sparse(g, tdev)
    adjacency = igl.adjacency_matrix(gf).astype(np.float64)
    uniform = sp.diags(1.0 / np.asarray(adjacency.sum(1)).ravel()) @ adjacency - sp.eye(len(gv))
    lap_op = _torch_sparse(uniform, tdev)
    topology = K.surface_topology(gv, gf, device)
    pairs = topology.face_pairs.long()
    faces = torch.as_tensor(gf, device=tdev).long()
    components = system.components
    cyl = blocking_cylinders()
    ends, dirs, radii = (torch.as_tensor(a, dtype=torch.float32, device=tdev) for a in (cyl.ends, cyl.directions, cyl.radii))
    bv64, bf64 = np.ascontiguousarray(bv, dtype=np.float64), np.ascontiguousarray(bf, dtype=np.int64)

    class Solve(torch.autograd.Function):
        @staticmethod
        def forward(ctx, rhs):
            return system.solve(rhs)

        @staticmethod
        def backward(ctx, grad):
            return system.solve(grad.contiguous())

    def poisson(jac):  # jac (F, 3 coords, 3 dirs) -> per-face rows (3F, 3 coords) as in NJF
        rhs = torch.sparse.mm(rhs_op, jac.transpose(1, 2).reshape(3 * nf, 3).double())
        phi = Solve.apply(rhs)
        return (phi + (system.centroids - system.component_means(phi))[components]).float()

    jac0 = torch.sparse.mm(grad_op, torch.as_tensor(gv, device=tdev)).reshape(nf, 3, 3).transpose(1, 2)
    jac = jac0.float().contiguous().requires_grad_()
    optimizer = torch.optim.Adam([jac], lr=0.002)

    def step(it: int) -> None:
        v = poisson(jac)
        tri = v[faces]
        normals = torch.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], dim=1)
        generator = torch.Generator(device=tdev).manual_seed(it)
        face_ids = torch.multinomial(normals.detach().norm(dim=1), samples, replacement=True, generator=generator)
        r1, r2 = torch.rand(2, samples, 1, device=tdev, generator=generator)
        s = r1.sqrt()
        t = tri[face_ids]
        points = (1 - s) * t[:, 0] + s * (1 - r2) * t[:, 1] + s * r2 * t[:, 2]

        def collision():
            dist, _, closest, _ = igl.signed_distance(
                points.detach().double().cpu().numpy(), bv64, bf64, igl.SIGNED_DISTANCE_TYPE_PSEUDONORMAL
            )
            sign = torch.as_tensor(np.sign(dist), dtype=torch.float32, device=tdev)
            d = sign * (points - torch.as_tensor(closest, dtype=torch.float32, device=tdev)).norm(dim=1)
            return torch.relu(EPS - d).mean()

        def blocking():
            rel = points[:, None, :] - ends[None]
            depth = (rel * dirs[None]).sum(-1)
            radial = (rel - depth[..., None] * dirs[None]).norm(dim=-1)
            return (depth * ((depth > 0) & (radial < radii[None]))).sum(1).mean()

        def symmetry():
            mirrored = points * torch.tensor([-1.0, 1.0, 1.0], device=tdev)
            with torch.no_grad():  # nearest neighbours; both Chamfer directions are equal (see symmetry.py)
                nn = torch.cat([torch.cdist(mirrored[s : s + CDIST_ROWS], points).argmin(1) for s in range(0, samples, CDIST_ROWS)])
            return 2.0 * ((mirrored - points[nn]) ** 2).sum(1).mean()

        def laplacian():
            return (torch.sparse.mm(lap_op, v.double()) ** 2).sum(1).mean()

        def normal():
            unit = torch.nn.functional.normalize(normals, dim=1)
            return (1 - (unit[pairs[:, 0]] * unit[pairs[:, 1]]).sum(1)).mean()

        terms = {"collision": collision, "blocking": blocking, "symmetry": symmetry, "laplacian": laplacian, "normal": normal}
        loss = sum(WEIGHTS[name] * terms[name]() for name in chosen)
        optimizer.zero_grad()
        loss.backward()
        optimizer.step()

    return step


def _torch_sparse(matrix, device):
    import torch

    coo = matrix.tocoo()
    indices = torch.as_tensor(np.stack([coo.row, coo.col]), dtype=torch.long)
    return torch.sparse_coo_tensor(indices, torch.as_tensor(coo.data), coo.shape, device=device, check_invariants=False).coalesce()


def _time_solvers(n_vertices: int) -> dict:
    """Factor and solve times of the Poisson candidates on the skirt of ``n_vertices``."""
    import cholespy
    import scipy.sparse.linalg as spla
    import torch
    import warp as wp
    import warp.optim.linear as wpl
    import warp.sparse as wps

    from tailor_warp.kernels import njf_operators

    gv, gf = skirt(n_vertices)
    ops = njf_operators(gv, gf)
    a = ops.reduced_laplacian().tocoo()
    n = a.shape[0]
    rng = np.random.default_rng(0)
    b = a @ (gv[ops.free] + rng.normal(scale=0.01, size=(n, 3)))
    # a next-iteration right-hand side: what one Adam step (lr 0.002) changes
    b_next = b + 0.002 * np.abs(b).mean() * rng.normal(size=b.shape)
    row: dict = {"vertices": len(gv)}

    start = time.perf_counter()
    chol = cholespy.CholeskySolverD(
        n, torch.as_tensor(a.row, dtype=torch.int32), torch.as_tensor(a.col, dtype=torch.int32), torch.as_tensor(a.data), cholespy.MatrixType.COO
    )
    row["cholespy_factor_ms"] = 1000 * (time.perf_counter() - start)
    bt, xt = torch.as_tensor(b_next), torch.empty(n, 3, dtype=torch.float64)
    row["cholespy_solve_ms"] = _best_ms(lambda: chol.solve(bt, xt))

    start = time.perf_counter()
    lu = spla.splu(a.tocsc())
    row["superlu_factor_ms"] = 1000 * (time.perf_counter() - start)
    row["superlu_solve_ms"] = _best_ms(lambda: lu.solve(b_next))

    if n_vertices > CG_MAX_VERTICES:
        return row  # Warp's CG costs minutes per solve on the CPU beyond this size
    x_prev = lu.solve(b)
    matrix = wps.bsr_from_triplets(n, n, wp.array(a.row, dtype=int), wp.array(a.col, dtype=int), wp.array(a.data, dtype=wp.float64))
    wpl.cg(matrix, wp.array(b[:, 0], dtype=wp.float64), wp.zeros(n, dtype=wp.float64), maxiter=2, use_cuda_graph=False)  # compile
    cg_ms, iterations, residual = 0.0, 0, 0.0
    for c in range(3):  # warm-started from the previous right-hand side's solution
        x = wp.array(x_prev[:, c].copy(), dtype=wp.float64)
        start = time.perf_counter()
        it, err, _ = wpl.cg(matrix, wp.array(b_next[:, c], dtype=wp.float64), x, tol=CG_TOLERANCE, maxiter=CG_MAX_ITERATIONS, use_cuda_graph=False)
        cg_ms += 1000 * (time.perf_counter() - start)
        iterations += int(it.numpy()[0]) if hasattr(it, "numpy") else int(it)
        residual = max(residual, float(err.numpy()[0]) if hasattr(err, "numpy") else float(err))
    bx, y = wp.array(b_next[:, 0], dtype=wp.float64), wp.zeros(n, dtype=wp.float64)
    spmv_ms = _best_ms(lambda: wps.bsr_mv(matrix, bx, y))
    # the floor: CG cannot beat one sparse product per iteration, whatever its overheads
    row |= {"warp_cg_warm_solve_ms": cg_ms, "warp_cg_iterations": iterations, "warp_cg_residual": residual, "warp_cg_floor_ms": iterations * spmv_ms}
    return row


def _best_ms(fn, repeats: int = 3) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1000 * min(times)
