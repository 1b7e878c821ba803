"""The torch face of the kernels: each operator is a ``torch.autograd.Function``.

Tensors cross into Warp with ``wp.from_torch`` (no copy: contiguous tensors are shared) and come
back as torch tensors the kernels wrote in place; on CUDA, kernels run on torch's current stream,
so no synchronization is needed. Backward passes launch the Warp kernels' generated adjoints
(``adjoint=True``), except the NJF pair, whose operators are each other's transpose.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Iterator

import numpy as np
import torch
import warp as wp

from tailor_warp.errors import InvalidParameterError
from tailor_warp.kernels.blocking import Cylinders, blocking_loss_kernel
from tailor_warp.kernels.collision import MAX_QUERY_DISTANCE, BodyMesh, collision_loss_kernel, query_closest
from tailor_warp.kernels.njf import PoissonSystem, gradient_kernels
from tailor_warp.kernels.regularizers import LAPLACIAN_KINDS, SurfaceTopology, regularizer_kernels
from tailor_warp.kernels.sampling import sampling_kernels
from tailor_warp.kernels.symmetry import MirrorGrid, chamfer_loss_kernel, nearest_mirror_neighbours

_SCALARS = {torch.float32: wp.float32, torch.float64: wp.float64}
# The collision query searches eps + this far for the closest body point; beyond it a point is
# known to carry no loss once it is known to be outside. Any margin > 0 is exact.
COLLISION_MARGIN = 1e-3


def _scalar(t: torch.Tensor) -> type:
    if t.dtype not in _SCALARS:
        raise InvalidParameterError(f"tensor dtype {t.dtype} is not supported: expected torch.float32 or torch.float64")
    return _SCALARS[t.dtype]


def _vec3(t: torch.Tensor) -> type:
    return wp.types.vector(3, _scalar(t))


def _wp(t: torch.Tensor, dtype: type | None = None) -> wp.array:
    """A Warp view of ``t`` (no copy when ``t`` is contiguous); never attaches a torch grad."""
    return wp.from_torch(t.detach().contiguous(), dtype=dtype, requires_grad=False)


def _wp_scalar_array(t: torch.Tensor) -> wp.array:
    return _wp(t.reshape(1), _scalar(t))


@contextlib.contextmanager
def _on_torch_stream(device: torch.device) -> Iterator[str]:
    """Run Warp launches on torch's current stream of ``device``; yields the Warp device name."""
    wp.init()  # idempotent; the losses may be the first Warp call of a process
    wp_device = wp.device_from_torch(device)
    if wp_device.is_cuda:
        # Entering waits for Warp's own stream (where BVHs are built); inside a CUDA graph capture
        # that wait would join an uncaptured stream, and the caller synchronized before capturing.
        capturing = torch.cuda.is_current_stream_capturing()
        with wp.ScopedStream(wp.stream_from_torch(device), sync_enter=not capturing):
            yield wp_device.alias
    else:
        yield wp_device.alias


def _points3(points: torch.Tensor, name: str = "points") -> torch.Tensor:
    if points.ndim != 2 or points.shape[1] != 3:
        raise InvalidParameterError(f"{name} have shape {tuple(points.shape)}: expected (N, 3)")
    return points


# ---------------------------------------------------------------------------------------- NJF


def _apply_gradient(system: PoissonSystem, vertices: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """W G V: (F, 3, 3) Jacobians, in the system's dtype."""
    forward, _ = gradient_kernels(_SCALARS[system.dtype])
    mat33 = wp.types.matrix((3, 3), _SCALARS[system.dtype])
    out = torch.empty((system.n_faces, 3, 3), dtype=system.dtype, device=vertices.device)
    with _on_torch_stream(vertices.device) as dev:
        wp.launch(
            forward,
            system.n_faces,
            inputs=[_wp(system.basis, mat33), _wp(system.faces, wp.vec3i), _wp(weight), _wp(vertices, _vec3(vertices))],
            outputs=[_wp(out, mat33)],
            device=dev,
        )
    return out


def _apply_gradient_transpose(system: PoissonSystem, jacobians: torch.Tensor, weight: torch.Tensor) -> torch.Tensor:
    """G^T W J: (V, 3), in the system's dtype."""
    _, transpose = gradient_kernels(_SCALARS[system.dtype])
    mat33 = wp.types.matrix((3, 3), _SCALARS[system.dtype])
    out = torch.zeros((system.n_vertices, 3), dtype=system.dtype, device=jacobians.device)
    with _on_torch_stream(jacobians.device) as dev:
        wp.launch(
            transpose,
            system.n_faces,
            inputs=[_wp(system.basis, mat33), _wp(system.faces, wp.vec3i), _wp(weight), _wp(jacobians, mat33)],
            outputs=[_wp(out, _vec3(out))],
            device=dev,
        )
    return out


class _JacobiansFromVertices(torch.autograd.Function):
    @staticmethod
    def forward(ctx, vertices: torch.Tensor, system: PoissonSystem) -> torch.Tensor:
        ctx.system = system
        return _apply_gradient(system, vertices, system.ones)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        system = ctx.system
        return _apply_gradient_transpose(system, grad.to(system.dtype), system.ones), None


class _VerticesFromJacobians(torch.autograd.Function):
    @staticmethod
    def forward(ctx, jacobians: torch.Tensor, system: PoissonSystem) -> torch.Tensor:
        ctx.system = system
        rhs = _apply_gradient_transpose(system, jacobians, system.areas).double()
        phi = system.solve(rhs)
        phi += (system.centroids - system.component_means(phi))[system.components]
        return phi.to(system.dtype)

    @staticmethod
    def backward(ctx, grad: torch.Tensor):
        system = ctx.system
        g = grad.double()
        g = g - system.component_means(g)[system.components]  # the centroid shift is a symmetric projection
        grad_rhs = system.solve(g).to(system.dtype)  # L is symmetric: the same factor serves
        return _apply_gradient(system, grad_rhs, system.areas), None


def _checked_njf_input(system: PoissonSystem, t: torch.Tensor, shape: tuple[int, ...], name: str) -> torch.Tensor:
    if tuple(t.shape) != shape:
        raise InvalidParameterError(f"{name} have shape {tuple(t.shape)}: expected {shape} for this template")
    if t.device != torch.device(system.device) and not (t.is_cuda and system.device.startswith("cuda") and t.device.index == torch.device(system.device).index):
        raise InvalidParameterError(f"{name} are on {t.device}: expected the Poisson system's device {system.device}")
    return t.to(system.dtype)


def jacobians_from_vertices(system: PoissonSystem, vertices: torch.Tensor) -> torch.Tensor:
    """Per-face Jacobians J = G V (F, 3, 3) of ``vertices`` (V, 3) on the template's faces."""
    v = _checked_njf_input(system, vertices, (system.n_vertices, 3), "vertices")
    return _JacobiansFromVertices.apply(v, system)


def vertices_from_jacobians(system: PoissonSystem, jacobians: torch.Tensor) -> torch.Tensor:
    """Vertices (V, 3) solving the Poisson system for ``jacobians`` (F, 3, 3), component centroids fixed."""
    j = _checked_njf_input(system, jacobians, (system.n_faces, 3, 3), "jacobians")
    return _VerticesFromJacobians.apply(j, system)


# ----------------------------------------------------------------------------------- sampling


class _Interpolate(torch.autograd.Function):
    @staticmethod
    def forward(ctx, vertices, faces, face_ids, barycentrics):
        _, _, interpolate = sampling_kernels(_scalar(vertices))
        vec3 = _vec3(vertices)
        points = torch.empty((len(face_ids), 3), dtype=vertices.dtype, device=vertices.device)
        ctx.save_for_backward(vertices, faces, face_ids, barycentrics)
        with _on_torch_stream(vertices.device) as dev:
            wp.launch(
                interpolate,
                len(face_ids),
                inputs=[_wp(vertices, vec3), _wp(faces, wp.vec3i), _wp(face_ids), _wp(barycentrics, vec3)],
                outputs=[_wp(points, vec3)],
                device=dev,
            )
        return points

    @staticmethod
    def backward(ctx, grad):
        vertices, faces, face_ids, barycentrics = ctx.saved_tensors
        _, _, interpolate = sampling_kernels(_scalar(vertices))
        vec3 = _vec3(vertices)
        grad_vertices = torch.zeros_like(vertices)
        with _on_torch_stream(vertices.device) as dev:
            wp.launch(
                interpolate,
                len(face_ids),
                inputs=[_wp(vertices, vec3), _wp(faces, wp.vec3i), _wp(face_ids), _wp(barycentrics, vec3)],
                outputs=[_wp(torch.empty_like(grad), vec3)],
                adj_inputs=[_wp(grad_vertices, vec3), None, None, None],
                adj_outputs=[_wp(grad.to(vertices.dtype), vec3)],
                adjoint=True,
                device=dev,
            )
        return grad_vertices, None, None, None


def sample_surface(
    vertices: torch.Tensor, faces: torch.Tensor, n: int, seed: int | torch.Tensor
) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """``(points (n, 3), face_ids (n,) int32, barycentrics (n, 3))``: n area-weighted surface samples.

    The draw is a function of ``seed`` (and the current face areas) only; ``points`` is
    differentiable with respect to ``vertices``. Use a new seed each iteration for fresh samples.
    ``seed`` is an int or a one-element integer tensor on the vertices' device (which a CUDA graph
    can advance without the host); only its low 31 bits count.
    """
    _points3(vertices, "vertices")
    if n < 1:
        raise InvalidParameterError(f"sample count n={n} is not positive: expected n >= 1")
    if isinstance(seed, torch.Tensor):
        if seed.numel() != 1 or seed.dtype.is_floating_point or seed.device != vertices.device:
            raise InvalidParameterError(f"seed tensor {tuple(seed.shape)} {seed.dtype} on {seed.device}: expected one integer "
                                        f"on the vertices' device {vertices.device}")
        seeds = (seed.reshape(1) & 0x7FFFFFFF).to(torch.int32)
    else:
        seeds = torch.full((1,), int(seed) & 0x7FFFFFFF, dtype=torch.int32, device=vertices.device)
    faces = faces.to(device=vertices.device, dtype=torch.int32)
    face_areas, draw, _ = sampling_kernels(_scalar(vertices))
    vec3 = _vec3(vertices)
    areas = torch.empty(len(faces), dtype=torch.float32, device=vertices.device)
    cdf = torch.empty_like(areas)
    face_ids = torch.empty(n, dtype=torch.int32, device=vertices.device)
    barycentrics = torch.empty((n, 3), dtype=vertices.dtype, device=vertices.device)
    with _on_torch_stream(vertices.device) as dev:
        wp.launch(face_areas, len(faces), inputs=[_wp(vertices, vec3), _wp(faces, wp.vec3i)], outputs=[_wp(areas)], device=dev)
    # torch's scan, not Warp's: Warp's frees its scratch memory synchronously, which a CUDA graph capture forbids
    torch.cumsum(areas, dim=0, out=cdf)
    with _on_torch_stream(vertices.device) as dev:
        wp.launch(draw, n, inputs=[_wp(seeds), _wp(cdf)], outputs=[_wp(face_ids), _wp(barycentrics, vec3)], device=dev)
    return _Interpolate.apply(vertices, faces, face_ids, barycentrics), face_ids, barycentrics


# ------------------------------------------------------------------------------------- losses


def _adjoint_loss(kernel, dim, inputs: list, grad_out: torch.Tensor) -> torch.Tensor:
    """Gradient w.r.t. the points ``inputs[0]`` (N, 3) of a kernel summing into a one-element loss."""
    points = inputs[0]
    grad_points = torch.zeros_like(points)
    wp_inputs, adj_inputs = [], []
    for k, x in enumerate(inputs):
        if isinstance(x, torch.Tensor):
            wp_inputs.append(_wp(x, wp.vec3 if x.ndim == 2 and x.shape[1] == 3 and x.dtype == torch.float32 else None))
            adj_inputs.append(_wp(grad_points, wp.vec3) if k == 0 else None)
        else:
            wp_inputs.append(x)
            adj_inputs.append(type(x)(0) if isinstance(x, (int, float)) else None)
    with _on_torch_stream(points.device) as dev:
        wp.launch(
            kernel,
            dim,
            inputs=wp_inputs,
            outputs=[_wp(torch.zeros(1, dtype=torch.float32, device=points.device))],
            adj_inputs=adj_inputs,
            adj_outputs=[_wp(grad_out.reshape(1).to(torch.float32))],
            adjoint=True,
            device=dev,
        )
    return grad_points


def _forward_loss(kernel, dim, inputs: list, device: torch.device) -> torch.Tensor:
    """The one-element loss a kernel sums over ``inputs`` (tensors become Warp views)."""
    loss = torch.zeros(1, dtype=torch.float32, device=device)
    wp_inputs = [
        _wp(x, wp.vec3 if x.ndim == 2 and x.shape[1] == 3 and x.dtype == torch.float32 else None) if isinstance(x, torch.Tensor) else x
        for x in inputs
    ]
    with _on_torch_stream(device) as dev:
        wp.launch(kernel, dim, inputs=wp_inputs, outputs=[_wp(loss)], device=dev)
    return loss[0]


def closest_on_body(points: torch.Tensor, body: BodyMesh, bound: float = MAX_QUERY_DISTANCE) -> tuple[torch.Tensor, torch.Tensor]:
    """``(closest (N, 3), signs (N,))`` float32 tensors of ``points`` on ``body`` (see
    :func:`tailor_warp.kernels.collision.query_closest`), allocated by torch, so that a CUDA graph
    owns them."""
    p = _loss_points(points, body.device, "body")
    closest = torch.empty_like(p)
    signs = torch.empty(len(p), dtype=torch.float32, device=p.device)
    with _on_torch_stream(p.device):
        query_closest(_wp(p, wp.vec3), body, bound=bound, out=(_wp(closest, wp.vec3), _wp(signs)))
    return closest, signs


class _CollisionLoss(torch.autograd.Function):
    @staticmethod
    def forward(ctx, points, body: BodyMesh, eps: float):
        closest, signs = closest_on_body(points, body, bound=max(float(eps), 0.0) + COLLISION_MARGIN)
        inputs = [points, closest, signs, float(eps), 1.0 / len(points)]
        ctx.inputs = inputs
        return _forward_loss(collision_loss_kernel, len(points), inputs, points.device)

    @staticmethod
    def backward(ctx, grad):
        return _adjoint_loss(collision_loss_kernel, len(ctx.inputs[0]), ctx.inputs, grad), None, None


def _warp_device(t: torch.Tensor) -> str:
    wp.init()
    return wp.device_from_torch(t.device).alias


def _loss_points(points: torch.Tensor, device: str, what: str) -> torch.Tensor:
    """``points`` as float32 (the precision of Warp's BVH and of the mirror grid) after checks."""
    _points3(points)
    if len(points) == 0:
        raise InvalidParameterError("points are empty: expected at least one sample")
    if _warp_device(points) != device:
        raise InvalidParameterError(f"points are on {points.device}: expected the {what}'s device {device}")
    return points.to(torch.float32)


def collision_loss(points: torch.Tensor, body: BodyMesh, eps: float = 0.005) -> torch.Tensor:
    """L_coll = mean(max(eps - d, 0)), d the signed distance of ``points`` (N, 3) to ``body``."""
    return _CollisionLoss.apply(_loss_points(points, body.device, "body"), body, eps)


class _BlockingLoss(torch.autograd.Function):
    @staticmethod
    def forward(ctx, points, ends, directions, radii):
        inputs = [points, ends, directions, radii, 1.0 / len(points)]
        ctx.inputs = inputs
        return _forward_loss(blocking_loss_kernel, (len(points), len(radii)), inputs, points.device)

    @staticmethod
    def backward(ctx, grad):
        dim = (len(ctx.inputs[0]), len(ctx.inputs[3]))
        return _adjoint_loss(blocking_loss_kernel, dim, ctx.inputs, grad), None, None, None


def blocking_loss(points: torch.Tensor, cylinders: Cylinders) -> torch.Tensor:
    """L_blk = mean_i sum_k t_ik [p_i inside cylinder k], t the depth past the closed end."""
    p = _loss_points(points, _warp_device(points), "points")
    if len(cylinders) == 0:
        return p.sum() * 0.0
    return _BlockingLoss.apply(p, *cylinders.tensors(p.device))


class _SymmetryLoss(torch.autograd.Function):
    @staticmethod
    def forward(ctx, points, bounds: np.ndarray | None, grid: MirrorGrid | None, area: float | None):
        if bounds is None:
            x_max = points[:, 0].abs().max()
            lo = torch.stack([-x_max, points[:, 1].min(), points[:, 2].min()])
            hi = torch.stack([x_max, points[:, 1].max(), points[:, 2].max()])
            bounds = torch.stack([lo, hi]).cpu().numpy().astype(np.float64)
        neighbours = torch.empty(len(points), dtype=torch.int32, device=points.device)
        with _on_torch_stream(points.device):
            nearest_mirror_neighbours(_wp(points, wp.vec3), bounds, grid=grid, out=_wp(neighbours), area=area)
        inputs = [points, neighbours, 2.0 / len(points)]
        ctx.inputs = inputs
        return _forward_loss(chamfer_loss_kernel, len(points), inputs, points.device)

    @staticmethod
    def backward(ctx, grad):
        return _adjoint_loss(chamfer_loss_kernel, len(ctx.inputs[0]), ctx.inputs, grad), None, None, None


def symmetry_loss(points: torch.Tensor, bounds: np.ndarray | None = None, grid: MirrorGrid | None = None,
                  area: float | None = None) -> torch.Tensor:
    """L_sym: symmetric Chamfer distance (squared) between ``points`` and their mirror across x = 0.

    ``bounds`` (2, 3), a box around the points and their mirror images, sizes the neighbour
    search; the result is exact for any box that holds them. Without it the box is read from the
    points, a device-to-host copy that makes a CUDA caller wait for the GPU on every call. ``grid``
    (from :func:`tailor_warp.kernels.symmetry.mirror_grid`) is rebuilt in place; a caller that
    gives one keeps it, as a CUDA graph must (a new grid per call otherwise). ``area``, the area
    of the surface the points lie on, sizes the grid's cells (see ``nearest_mirror_neighbours``).
    """
    if bounds is not None:
        bounds = np.asarray(bounds, dtype=np.float64)
        if bounds.shape != (2, 3) or not np.isfinite(bounds).all() or (bounds[1] < bounds[0]).any():
            raise InvalidParameterError(f"symmetry bounds must be a finite (2, 3) box [low, high], got {bounds.tolist()}")
    return _SymmetryLoss.apply(_loss_points(points, _warp_device(points), "points"), bounds, grid, area)


class _LaplacianLoss(torch.autograd.Function):
    @staticmethod
    def forward(ctx, vertices, topology: SurfaceTopology, kind: str):
        kernels = regularizer_kernels(_scalar(vertices))
        vec3 = _vec3(vertices)
        delta = torch.zeros_like(vertices)
        loss = torch.zeros(1, dtype=vertices.dtype, device=vertices.device)
        scale = 1.0 / topology.n_vertices
        inverse_degree = topology.inverse_degree.to(vertices.dtype)
        if kind == "uniform":
            lap_inputs = [vertices, topology.edges, inverse_degree]
            lap_types = [vec3, wp.vec2i, None]
            lap_dim = len(topology.edges)
        else:
            lap_inputs = [vertices, topology.faces]
            lap_types = [vec3, wp.vec3i]
            lap_dim = len(topology.faces)
        with _on_torch_stream(vertices.device) as dev:
            wp.launch(kernels[kind], lap_dim, inputs=[_wp(x, t) for x, t in zip(lap_inputs, lap_types)], outputs=[_wp(delta, vec3)], device=dev)
            wp.launch(kernels["mean_squared_norm"], len(delta), inputs=[_wp(delta, vec3), scale], outputs=[_wp(loss)], device=dev)
        ctx.state = (kind, lap_inputs, lap_types, lap_dim, delta, scale)
        return loss[0]

    @staticmethod
    def backward(ctx, grad):
        kind, lap_inputs, lap_types, lap_dim, delta, scale = ctx.state
        vertices = lap_inputs[0]
        kernels = regularizer_kernels(_scalar(vertices))
        vec3 = _vec3(vertices)
        grad_delta = torch.zeros_like(delta)
        grad_vertices = torch.zeros_like(vertices)
        with _on_torch_stream(vertices.device) as dev:
            wp.launch(
                kernels["mean_squared_norm"],
                len(delta),
                inputs=[_wp(delta, vec3), scale],
                outputs=[_wp(torch.zeros(1, dtype=vertices.dtype, device=vertices.device))],
                adj_inputs=[_wp(grad_delta, vec3), 0.0],
                adj_outputs=[_wp(grad.reshape(1).to(vertices.dtype))],
                adjoint=True,
                device=dev,
            )
            wp.launch(
                kernels[kind],
                lap_dim,
                inputs=[_wp(x, t) for x, t in zip(lap_inputs, lap_types)],
                outputs=[_wp(torch.zeros_like(delta), vec3)],
                adj_inputs=[_wp(grad_vertices, vec3)] + [None] * (len(lap_inputs) - 1),
                adj_outputs=[_wp(grad_delta, vec3)],
                adjoint=True,
                device=dev,
            )
        return grad_vertices, None, None


def laplacian_loss(vertices: torch.Tensor, topology: SurfaceTopology, kind: str = "uniform") -> torch.Tensor:
    """L_lap = mean_v |(C X)_v|^2 with uniform or cotangent weights C (see regularizers)."""
    if kind not in LAPLACIAN_KINDS:
        raise InvalidParameterError(f"Laplacian kind {kind!r} is unknown: expected one of {', '.join(LAPLACIAN_KINDS)}")
    _points3(vertices, "vertices")
    return _LaplacianLoss.apply(vertices, topology, kind)


class _VertexLoss(torch.autograd.Function):
    """A Warp kernel that sums a loss over ``dim`` threads from ``vertices`` and fixed ``rest``.

    ``rest`` holds Warp arrays and scalars in the kernel's argument order after the vertices; the
    gradient comes from the kernel's adjoint, with respect to the vertices only.
    """

    @staticmethod
    def forward(ctx, vertices, kernel: wp.Kernel, dim: int, rest: tuple):
        loss = torch.zeros(1, dtype=vertices.dtype, device=vertices.device)
        with _on_torch_stream(vertices.device) as dev:
            wp.launch(kernel, dim, inputs=[_wp(vertices, _vec3(vertices)), *rest], outputs=[_wp(loss)], device=dev)
        ctx.save_for_backward(vertices)
        ctx.state = (kernel, dim, rest)
        return loss[0]

    @staticmethod
    def backward(ctx, grad):
        (vertices,) = ctx.saved_tensors
        kernel, dim, rest = ctx.state
        vec3 = _vec3(vertices)
        grad_vertices = torch.zeros_like(vertices)
        with _on_torch_stream(vertices.device) as dev:
            wp.launch(
                kernel,
                dim,
                inputs=[_wp(vertices, vec3), *rest],
                outputs=[_wp(torch.zeros(1, dtype=vertices.dtype, device=vertices.device))],
                adj_inputs=[_wp(grad_vertices, vec3)] + [type(x)(0) if isinstance(x, float) else None for x in rest],
                adj_outputs=[_wp(grad.reshape(1).to(vertices.dtype))],
                adjoint=True,
                device=dev,
            )
        return grad_vertices, None, None, None


def normal_consistency_loss(vertices: torch.Tensor, topology: SurfaceTopology) -> torch.Tensor:
    """L_nc = mean over adjacent face pairs of 1 - cos(n_1, n_2)."""
    _points3(vertices, "vertices")
    pairs = topology.face_pairs
    if len(pairs) == 0:
        return vertices.sum() * 0.0
    kernel = regularizer_kernels(_scalar(vertices))["normal_consistency"]
    rest = (_wp(topology.faces, wp.vec3i), _wp(pairs, wp.vec2i), 1.0 / len(pairs))
    return _VertexLoss.apply(vertices, kernel, len(pairs), rest)


def angle_barrier_loss(vertices: torch.Tensor, topology: SurfaceTopology, min_angle_deg: float) -> torch.Tensor:
    """L_angle = mean over faces of sum over corners of relu(cot(angle) - cot(min_angle_deg))^2.

    Zero while every corner is at least ``min_angle_deg``; see :mod:`tailor_warp.kernels.regularizers`.
    """
    _points3(vertices, "vertices")
    if not 0.0 < min_angle_deg < 60.0:
        raise InvalidParameterError(f"min_angle_deg must lie in (0, 60) degrees (a triangle's smallest angle), got {min_angle_deg}")
    faces = topology.faces
    if len(faces) == 0:
        return vertices.sum() * 0.0
    kernel = regularizer_kernels(_scalar(vertices))["angle_barrier"]
    rest = (_wp(faces, wp.vec3i), 1.0 / math.tan(math.radians(min_angle_deg)), 1.0 / len(faces))
    return _VertexLoss.apply(vertices, kernel, len(faces), rest)
