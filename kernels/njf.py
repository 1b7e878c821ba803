"""Neural Jacobian Fields: the per-face gradient operator G, its transpose and the Poisson system.

A template mesh (V, F) is deformed through per-face Jacobians J (F x 3 x 3) instead of vertex
positions. ``J[f][c][d] = dPhi_c / dx_d`` on face f: rows are the output coordinates, columns the
directions of the template's tangent space (a linear map is constant per triangle, so its
derivative along the face normal is zero: J of the template itself is the tangent projector).

Positions come back from Jacobians as the least-squares solution of the Poisson system

    L Phi = G^T diag(A) J,      L = G^T diag(A) G  (the cotangent Laplacian, V x V, PSD)

L is singular along one constant per connected component, which is why the reference NJF code
fails with "Matrix is not positive definite" on multi-component meshes. We pin the first vertex of
every component (drop its row and column), which makes the reduced matrix positive definite, then
translate each component so that its vertex centroid equals the template component's centroid:
the garment stays where the template was, and the result does not depend on which vertex was
pinned. Isolated vertices (referenced by no face) are components of their own and stay put.

The reduced matrix is factored once with CHOLMOD through cholespy (supernodal, METIS ordering),
on the CPU or the GPU, in float64. We chose it by measurement (``tailor bench njf --solvers``,
figures in benchmarks/README.md) over SciPy's SuperLU, a Jacobi-preconditioned CG warm-started
from the last iteration (hundreds of times slower) and cholespy's float32 factor (no faster on
the CPU, with an error of 2e-5 of the mesh's size against 4e-13).
Since L is symmetric, the backward pass is one more solve with the same factor.

On CUDA a template of at most ``DENSE_SOLVE_MAX_VERTICES`` free vertices is instead solved with the
dense inverse of the reduced matrix (float64, from torch's Cholesky on the GPU, built once): a solve
is then one matrix product, which reads the inverse once (0.8 GB at 10k vertices) at the GPU's
memory bandwidth, where CHOLMOD's two triangular solves run level by level; and a matrix product
can be captured in a CUDA graph, which cholespy's solve cannot (``tailor_warp.fit.graph``).
"""


import functools
from dataclasses import dataclass

import cholespy
import igl
import numpy as np
import scipy.sparse as sp
import torch
import trimesh
import warp as wp

from tailor_warp.devices import resolve_device
from tailor_warp.errors import InvalidMeshError, InvalidParameterError
from tailor_warp.mesh_arrays import checked_mesh

SOLVERS = ("auto", "cholespy", "dense")
# free vertices up to which CUDA solves with the dense inverse: 16k is 2 GB of float64 (and as much
# again while it is built), the most a fit on a shared GPU should hold; beyond, cholespy
DENSE_SOLVE_MAX_VERTICES = 16_384


@functools.cache
def gradient_kernels(scalar: type) -> tuple[wp.Kernel, wp.Kernel]:
    """(apply_gradient, apply_gradient_transpose) Warp kernels for ``scalar`` (float32 or float64).

    apply_gradient:            J[f] = w[f] * sum_k outer(V[F[f,k]], gb[f,k])          (J = W G V)
    apply_gradient_transpose:  out[F[f,k]] += w[f] * J[f] gb[f,k]                   (out = G^T W J)
    Each is the other's adjoint, so the torch bridge uses one as the backward of the other.
    """
    vec3 = wp.types.vector(3, scalar)
    mat33 = wp.types.matrix((3, 3), scalar)

    @wp.kernel(module="unique")
    def apply_gradient(
        basis: wp.array(dtype=mat33),
        faces: wp.array(dtype=wp.vec3i),
        weight: wp.array(dtype=scalar),
        vertices: wp.array(dtype=vec3),
        jacobians: wp.array(dtype=mat33),
    ):
        f = wp.tid()
        b = basis[f]
        tri = faces[f]
        j = wp.outer(vertices[tri[0]], b[0]) + wp.outer(vertices[tri[1]], b[1]) + wp.outer(vertices[tri[2]], b[2])
        jacobians[f] = weight[f] * j

    @wp.kernel(module="unique")
    def apply_gradient_transpose(
        basis: wp.array(dtype=mat33),
        faces: wp.array(dtype=wp.vec3i),
        weight: wp.array(dtype=scalar),
        jacobians: wp.array(dtype=mat33),
        out: wp.array(dtype=vec3),
    ):
        f = wp.tid()
        b = basis[f]
        tri = faces[f]
        j = weight[f] * jacobians[f]
        for k in range(3):
            wp.atomic_add(out, tri[k], j * b[k])

    return apply_gradient, apply_gradient_transpose


@dataclass(frozen=True)
class NJFOperators:
    """The NJF operators of one template mesh in numpy, float64 (see :func:`njf_operators`).

    ``basis[f]`` holds the gradients of face f's three barycentric functions as rows; ``areas``
    are face areas; ``components`` labels each vertex with its connected component, ``pinned``
    holds the one vertex per component removed from the system, ``free`` the others (the rows of
    the factored matrix), ``centroids`` the template's per-component vertex centroids.
    """

    template: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int32
    basis: np.ndarray  # (F, 3, 3) float64
    areas: np.ndarray  # (F,) float64
    components: np.ndarray  # (V,) int64
    pinned: np.ndarray  # (C,) int64
    free: np.ndarray  # (V - C,) int64
    centroids: np.ndarray  # (C, 3) float64
    laplacian: sp.csr_matrix  # (V, V) float64, L = G^T diag(A) G

    @property
    def n_vertices(self) -> int:
        return len(self.template)

    @property
    def n_components(self) -> int:
        return len(self.pinned)

    def reduced_laplacian(self) -> sp.csr_matrix:
        """L without the pinned rows and columns: symmetric positive definite."""
        return self.laplacian[self.free][:, self.free].tocsr()


def face_gradient_basis(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(basis (F,3,3), areas (F,))``: rows of basis[f] are the gradients of face f's barycentrics.

    grad B_k = n x e_k / (2A), with e_k the edge opposite corner k oriented counter-clockwise.
    Raises InvalidMeshError on degenerate (zero-area) faces, where the gradient is undefined.
    """
    p = vertices[faces]  # (F, 3 corners, 3)
    cross = np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
    double_area = np.linalg.norm(cross, axis=1)
    scale = np.abs(p).max() if len(p) else 1.0
    bad = np.flatnonzero(double_area <= 1e-14 * max(scale, 1e-30) ** 2)
    if len(bad):
        raise InvalidMeshError(
            f"mesh has {len(bad)} degenerate (zero-area) faces, first {bad[:5].tolist()}: "
            "expected triangles with non-zero area (remove or collapse them first)"
        )
    normal = cross / double_area[:, None]
    opposite = np.stack([p[:, 2] - p[:, 1], p[:, 0] - p[:, 2], p[:, 1] - p[:, 0]], axis=1)
    basis = np.cross(normal[:, None, :], opposite) / double_area[:, None, None]
    return basis, 0.5 * double_area


def njf_operators(vertices: np.ndarray, faces: np.ndarray) -> NJFOperators:
    """The NJF operators and Poisson matrix of the template ``(vertices, faces)`` (numpy, float64)."""
    v, f = checked_mesh(vertices, faces, "template")
    basis, areas = face_gradient_basis(v, f)
    n = len(v)
    # L_ij = sum_f A_f grad B_i . grad B_j over the faces holding both i and j.
    block = np.einsum("f,fid,fjd->fij", areas, basis, basis)
    rows = np.repeat(f, 3, axis=1).ravel()
    cols = np.tile(f, (1, 3)).ravel()
    laplacian = sp.csr_matrix((block.ravel(), (rows, cols)), shape=(n, n))

    labels = trimesh.graph.connected_component_labels(igl.edges(f.astype(np.int64)), node_count=n).astype(np.int64)
    n_comp = int(labels.max()) + 1
    # first vertex of each component (np.unique returns the first occurrence)
    _, pinned = np.unique(labels, return_index=True)
    pinned = pinned.astype(np.int64)
    free = np.setdiff1d(np.arange(n, dtype=np.int64), pinned)
    counts = np.bincount(labels, minlength=n_comp).astype(np.float64)
    centroids = np.stack([np.bincount(labels, weights=v[:, c], minlength=n_comp) for c in range(3)], axis=1) / counts[:, None]
    return NJFOperators(v, f, basis, areas, labels, pinned, free, centroids, laplacian)


@dataclass(frozen=True)
class PoissonSystem:
    """A template's NJF operators on one device, with the prefactored Poisson matrix.

    Built once per template by :func:`poisson_system`; :func:`tailor_warp.kernels.jacobians_from_vertices`
    and :func:`tailor_warp.kernels.vertices_from_jacobians` take it. ``dtype`` is the precision of
    vertices and Jacobians crossing it (the factor itself is always float64).
    """

    operators: NJFOperators
    device: str  # Warp device name
    dtype: torch.dtype  # torch.float32 or torch.float64
    basis: torch.Tensor  # (F, 3, 3)
    faces: torch.Tensor  # (F, 3) int32
    areas: torch.Tensor  # (F,)
    ones: torch.Tensor  # (F,) weights of the plain operator G
    components: torch.Tensor  # (V,) int64, float64 solve side
    counts: torch.Tensor  # (C, 1) float64
    centroids: torch.Tensor  # (C, 3) float64
    free: torch.Tensor  # (V - C,) int64
    factor: cholespy.CholeskySolverD | None  # one of factor and inverse is set
    inverse: torch.Tensor | None  # (V - C, V - C) float64, the reduced matrix's inverse

    @property
    def capturable(self) -> bool:
        """Whether a solve can be captured in a CUDA graph (a matrix product; cholespy's cannot)."""
        return self.inverse is not None and self.inverse.is_cuda

    @property
    def n_vertices(self) -> int:
        return self.operators.n_vertices

    @property
    def n_faces(self) -> int:
        return len(self.operators.faces)

    def solve(self, rhs: torch.Tensor) -> torch.Tensor:
        """x (V, 3) float64 with L x = rhs on the free vertices and x = 0 on the pinned ones."""
        b = rhs[self.free].contiguous()
        if self.inverse is not None:
            x = self.inverse @ b
        else:
            x = torch.empty_like(b)
            self.factor.solve(b, x)
        out = torch.zeros_like(rhs)
        out[self.free] = x
        return out

    def component_means(self, values: torch.Tensor) -> torch.Tensor:
        """(C, 3): the mean of ``values`` (V, 3, float64) over each connected component."""
        sums = torch.zeros((len(self.counts), 3), dtype=values.dtype, device=values.device)
        return sums.index_add_(0, self.components, values) / self.counts


def poisson_system(
    vertices: np.ndarray, faces: np.ndarray, device: str | None = None, dtype: torch.dtype = torch.float32,
    solver: str = "auto",
) -> PoissonSystem:
    """The prefactored NJF Poisson system of the template ``(vertices, faces)`` on ``device``.

    ``solver``: ``"cholespy"`` (CHOLMOD's factor), ``"dense"`` (the inverse, see the module
    docstring) or ``"auto"``: dense on CUDA up to ``DENSE_SOLVE_MAX_VERTICES`` free vertices,
    cholespy otherwise.
    """
    if dtype not in (torch.float32, torch.float64):
        raise InvalidParameterError(f"dtype {dtype} is not supported: expected torch.float32 or torch.float64")
    if solver not in SOLVERS:
        raise InvalidParameterError(f"Poisson solver {solver!r} is unknown: expected one of {', '.join(SOLVERS)}")
    device = resolve_device(device)
    ops = njf_operators(vertices, faces)
    tdev = torch.device(device)
    reduced = ops.reduced_laplacian().tocoo()
    if solver == "auto":
        solver = "dense" if tdev.type == "cuda" and len(ops.free) <= DENSE_SOLVE_MAX_VERTICES else "cholespy"
    factor = inverse = None
    if solver == "dense":
        inverse = _dense_inverse(reduced, tdev)
    else:
        factor = cholespy.CholeskySolverD(
            len(ops.free),
            torch.as_tensor(reduced.row, dtype=torch.int32, device=tdev),
            torch.as_tensor(reduced.col, dtype=torch.int32, device=tdev),
            torch.as_tensor(reduced.data, dtype=torch.float64, device=tdev),
            cholespy.MatrixType.COO,
        )
    counts = np.bincount(ops.components, minlength=ops.n_components).astype(np.float64)[:, None]
    return PoissonSystem(
        operators=ops,
        device=device,
        dtype=dtype,
        basis=torch.as_tensor(ops.basis, dtype=dtype, device=tdev),
        faces=torch.as_tensor(ops.faces, dtype=torch.int32, device=tdev),
        areas=torch.as_tensor(ops.areas, dtype=dtype, device=tdev),
        ones=torch.ones(len(ops.faces), dtype=dtype, device=tdev),
        components=torch.as_tensor(ops.components, device=tdev),
        counts=torch.as_tensor(counts, device=tdev),
        centroids=torch.as_tensor(ops.centroids, device=tdev),
        free=torch.as_tensor(ops.free, device=tdev),
        factor=factor,
        inverse=inverse,
    )


def _dense_inverse(reduced: sp.coo_matrix, device: torch.device) -> torch.Tensor:
    """The inverse of the positive definite ``reduced`` matrix, float64 on ``device``, by Cholesky."""
    n = reduced.shape[0]
    matrix = torch.zeros((n, n), dtype=torch.float64, device=device)
    rows = torch.as_tensor(reduced.row, dtype=torch.int64, device=device)
    cols = torch.as_tensor(reduced.col, dtype=torch.int64, device=device)
    matrix.index_put_((rows, cols), torch.as_tensor(reduced.data, dtype=torch.float64, device=device), accumulate=True)
    factor = torch.linalg.cholesky(matrix)
    del matrix
    return torch.cholesky_inverse(factor)
