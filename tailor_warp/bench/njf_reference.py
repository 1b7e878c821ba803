"""The reference side of ``tailor bench njf``: one fitting step as a competent torch user writes it.

The same loss as the Warp kernels (:mod:`tailor_warp.kernels`), term by term, differentiated by
torch autograd with every nearest neighbour and closest point held fixed (exact, as in the
kernels: the closest point's own motion is orthogonal to the distance gradient):

- NJF: G from ``igl.grad`` (rows reordered per face, as NJF does) and ``G^T diag(A)`` as torch
  sparse matrices; the solve is the Poisson system's own, built once, the one the Warp side uses
  (cholespy's factor on the CPU, the dense inverse on CUDA: ``kernels/njf.py``), wrapped as an
  autograd function (the backward is one more solve with the same factor).
- Sampling: ``torch.multinomial`` over the face areas, uniform barycentrics.
- L_coll: closest body points, then ``relu(eps - d)`` with d signed by the angle-weighted
  pseudo-normal of the closest feature (face, edge or vertex), the rule of libigl's
  ``signed_distance`` with ``PSEUDONORMAL`` and of Warp's ``mesh_query_point_sign_normal``.
- L_sym: the mirror Chamfer, one direction doubled (both are equal, see ``kernels/symmetry.py``).
- L_blk, L_lap (uniform, from ``igl.adjacency_matrix``) and L_nc (face pairs from
  ``igl.triangle_triangle_adjacency``) in plain torch.

Neighbour searches, per device (``search``):

- ``"tree"`` (the CPU reference): Chamfer neighbours from ``scipy.spatial.cKDTree`` built over
  the step's samples and queried with ``workers=1`` (the machine has 2 cores shared by other
  work, and Warp's CPU backend is one thread); closest points from libigl's AABB tree
  (``igl.AABB``) built once per body and queried every step.
- ``"torch"`` (the CUDA reference, any torch device): Chamfer neighbours by chunked brute force
  (``torch.cdist``, a GEMM per chunk, its 4 nearest re-measured exactly); closest points by a
  certified prefilter: a lower bound ``|p - c_T| - r_T`` on the distance to every triangle (c_T
  its centroid, r_T its farthest corner from it, one ``torch.cdist`` GEMM), the exact
  point-triangle distance to the ``candidates`` triangles of smallest bound, and every point
  whose best distance is not below the next bound searched again with 32 times as many (then all
  triangles), so the result is exact. Points deep inside, equidistant from a whole ring of the
  body, take the wider searches.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

# rows of one brute-force chunk: 2048 x 50k float32 distances = 400 MB
CHUNK_ROWS = 2048
# float32 GEMM distances are off by ~1e-6 m at body scale: a bound must clear the best distance by this
CERTIFY_MARGIN = 1e-4
CANDIDATES = 32


def closest_on_triangles(p: torch.Tensor, a: torch.Tensor, b: torch.Tensor, c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """``(closest (..., 3), feature (...))``: the closest point of each triangle (a, b, c) to p.

    Ericson's Voronoi-region test (Real-Time Collision Detection, 5.1.5), vectorized. ``feature``
    names where the closest point lies: 0 the face, 1-3 corner a, b, c, 4-6 the edge opposite
    corner a, b, c (libigl's face-edge order, so it indexes :class:`FeatureNormals`).
    """

    def dot(x, y):
        return (x * y).sum(-1)

    def ratio(num, den):
        return num / torch.where(den.abs() > 0, den, torch.ones_like(den))

    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp = p - b
    d3, d4 = dot(ab, bp), dot(ac, bp)
    cp = p - c
    d5, d6 = dot(ab, cp), dot(ac, cp)
    vc, vb, va = d1 * d4 - d3 * d2, d5 * d2 - d1 * d6, d3 * d6 - d5 * d4
    denom = ratio(torch.ones_like(va), va + vb + vc)
    v, w = vb * denom, vc * denom
    u = 1.0 - v - w
    feature = torch.zeros_like(d1, dtype=torch.long)
    # from the last region test to the first, so an earlier test wins as in the sequential code
    regions = [
        ((va <= 0) & (d4 - d3 >= 0) & (d5 - d6 >= 0), 4, (0.0, None, None), ratio(d4 - d3, (d4 - d3) + (d5 - d6))),  # edge bc
        ((vb <= 0) & (d2 >= 0) & (d6 <= 0), 5, (None, 0.0, None), ratio(d2, d2 - d6)),  # edge ca
        ((d6 >= 0) & (d5 <= d6), 3, (0.0, 0.0, 1.0), None),  # corner c
        ((vc <= 0) & (d1 >= 0) & (d3 <= 0), 6, (None, None, 0.0), ratio(d1, d1 - d3)),  # edge ab
        ((d3 >= 0) & (d4 <= d3), 2, (0.0, 1.0, 0.0), None),  # corner b
        ((d1 <= 0) & (d2 <= 0), 1, (1.0, 0.0, 0.0), None),  # corner a
    ]
    for mask, code, fixed, t in regions:
        if t is not None:  # on an edge: the free coordinate along it
            if code == 4:
                fixed = (0.0, 1.0 - t, t)
            elif code == 5:
                fixed = (1.0 - t, 0.0, t)
            else:
                fixed = (1.0 - t, t, 0.0)
        u, v, w = (torch.where(mask, torch.as_tensor(f, dtype=u.dtype, device=u.device), x) for f, x in zip(fixed, (u, v, w)))
        feature = torch.where(mask, torch.full_like(feature, code), feature)
    closest = u[..., None] * a + v[..., None] * b + w[..., None] * c
    return closest, feature


@dataclass(frozen=True)
class FeatureNormals:
    """Pseudo-normals of a body, per face: (F, 7, 3) for its face, 3 corners and 3 opposite edges.

    Corners take libigl's angle-weighted vertex normals, edges the normalized sum of their two
    faces' normals: the pseudo-normals whose sign test is exact on a closed surface.
    """

    vertices: torch.Tensor  # (V, 3)
    faces: torch.Tensor  # (F, 3) long
    normals: torch.Tensor  # (F, 7, 3)

    @staticmethod
    def of(vertices: np.ndarray, faces: np.ndarray, device: torch.device, dtype: torch.dtype) -> FeatureNormals:
        import igl

        v, f = np.ascontiguousarray(vertices, dtype=np.float64), np.ascontiguousarray(faces, dtype=np.int64)
        face_n = igl.per_face_normals(v, f, np.zeros(3))
        vertex_n = igl.per_vertex_normals(v, f, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE)
        edge_n, _, emap = igl.per_edge_normals(v, f, igl.PER_EDGE_NORMALS_WEIGHTING_TYPE_UNIFORM)
        nf = len(f)
        edges = edge_n[emap.reshape(3, nf).T]  # face-edge k of face f is emap[f + k * F], opposite corner k
        table = np.concatenate([face_n[:, None], vertex_n[f], edges], axis=1)
        return FeatureNormals(*(torch.as_tensor(x, dtype=t, device=device) for x, t in ((v, dtype), (f, torch.long), (table, dtype))))

    def signed_distance(self, p: torch.Tensor, closest: torch.Tensor, face: torch.Tensor, feature: torch.Tensor) -> torch.Tensor:
        """d = sign(n . (p - c)) |p - c| with n the pseudo-normal of the closest feature (>= 0 outside)."""
        n = self.normals[face, feature]
        r = p - closest
        sign = torch.where((r * n).sum(-1) >= 0, 1.0, -1.0).to(p.dtype)
        return sign * r.norm(dim=-1)


class ClosestPoints:
    """Closest body points and their signed distances, by libigl's AABB tree or a torch prefilter."""

    def __init__(self, body_v: np.ndarray, body_f: np.ndarray, search: str, device: torch.device, dtype: torch.dtype,
                 candidates: int = CANDIDATES) -> None:
        self.search, self.device, self.dtype, self.candidates = search, device, dtype, candidates
        self.body = FeatureNormals.of(body_v, body_f, device, dtype)
        self.v64, self.f64 = np.ascontiguousarray(body_v, dtype=np.float64), np.ascontiguousarray(body_f, dtype=np.int64)
        if search == "tree":
            import igl

            self.tree = igl.AABB()
            self.tree.init(self.v64, self.f64)  # once per body
        else:
            tri = self.body.vertices[self.body.faces]
            self.centre = self.body.vertices.mean(0)  # GEMM distances lose less to round-off near the origin
            self.centroids = tri.mean(1)
            self.radii = (tri - self.centroids[:, None]).norm(dim=-1).amax(1)
            self.centroids = self.centroids - self.centre

    def __call__(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """``(closest (N, 3), face (N,), feature (N,))`` of ``points``, not differentiated."""
        with torch.no_grad():
            p = points.detach().to(self.dtype)
            if self.search == "tree":
                _, face, _ = self.tree.squared_distance(self.v64, self.f64, p.double().cpu().numpy())
                face = torch.as_tensor(face, device=self.device)
            else:
                face = torch.cat([self._prefiltered(p[s : s + CHUNK_ROWS]) for s in range(0, len(p), CHUNK_ROWS)])
            closest, feature = self._on_faces(p, face)
            return closest, face, feature

    def signed_distance(self, points: torch.Tensor) -> torch.Tensor:
        """Signed distances (N,), differentiable in ``points`` with the closest points held fixed."""
        closest, face, feature = self(points)
        return self.body.signed_distance(points.to(self.dtype), closest, face, feature)

    def _on_faces(self, p: torch.Tensor, face: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        t = self.body.vertices[self.body.faces[face]]
        return closest_on_triangles(p, t[..., 0, :], t[..., 1, :], t[..., 2, :])

    def _prefiltered(self, p: torch.Tensor) -> torch.Tensor:
        """Closest faces of a chunk of points: exact distances to the candidates of smallest bound,
        widened 32-fold (then to every face) for the points the candidates do not certify."""
        bound = torch.cdist(p - self.centre, self.centroids) - self.radii
        face = torch.empty(len(p), dtype=torch.long, device=p.device)
        todo = torch.arange(len(p), device=p.device)
        k = self.candidates
        while len(todo):
            if k >= bound.shape[1]:
                face[todo] = self._nearest_face(p[todo], torch.arange(bound.shape[1], device=p.device).expand(len(todo), -1))
                break
            lower, order = bound[todo].topk(k + 1, dim=1, largest=False)
            tried = order[:, :-1]
            closest, _ = self._on_faces(p[todo, None].expand(-1, k, -1), tried)
            best, at = (closest - p[todo, None]).norm(dim=-1).min(1)
            face[todo] = tried.gather(1, at[:, None])[:, 0]
            # certified when no untried face can be closer: none has a bound under the (k+1)-th
            todo = todo[best + CERTIFY_MARGIN > lower[:, -1]]
            k *= 32
        return face

    def _nearest_face(self, p: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
        """The nearest of ``faces`` (N, K) to each point, brute force in chunks of about 2^20 pairs."""
        rows = max(1, (1 << 20) // faces.shape[1])
        out = []
        for s in range(0, len(p), rows):
            q, f = p[s : s + rows], faces[s : s + rows]
            closest, _ = self._on_faces(q[:, None].expand(-1, f.shape[1], -1), f)
            out.append(f.gather(1, (closest - q[:, None]).norm(dim=-1).argmin(1, keepdim=True))[:, 0])
        return torch.cat(out)


def mirror_neighbours(points: torch.Tensor, search: str) -> torch.Tensor:
    """For each point, the index of the point nearest to its mirror image across x = 0."""
    with torch.no_grad():
        p = points.detach()
        mirrored = p * torch.tensor([-1.0, 1.0, 1.0], dtype=p.dtype, device=p.device)
        if search == "tree":
            from scipy.spatial import cKDTree

            tree = cKDTree(p.double().cpu().numpy())
            _, nn = tree.query(mirrored.double().cpu().numpy(), k=1, workers=1)
            return torch.as_tensor(nn, device=p.device)
        # GEMM distances (|a|^2 + |b|^2 - 2 a.b) round off near-ties in float32: take the 4 nearest
        # by them, centred on the points (x stays 0: the mirror plane), then the exact nearest of those
        centre = p.mean(0) * torch.tensor([0.0, 1.0, 1.0], dtype=p.dtype, device=p.device)
        q, m = p - centre, mirrored - centre
        out = []
        for s in range(0, len(p), CHUNK_ROWS):
            rows = m[s : s + CHUNK_ROWS]
            near = torch.cdist(rows, q).topk(min(4, len(q)), dim=1, largest=False).indices
            exact = ((q[near] - rows[:, None]) ** 2).sum(-1)
            out.append(near.gather(1, exact.argmin(1, keepdim=True))[:, 0])
        return torch.cat(out)


class ReferenceStep:
    """The reference side of one step, built once per garment and body (see the module docstring).

    ``search`` is ``"tree"`` or ``"torch"`` (default: tree on the CPU, torch elsewhere); ``dtype``
    the precision of vertices, samples and losses (the solve is float64, as in the kernels).
    """

    def __init__(self, gv: np.ndarray, gf: np.ndarray, bv: np.ndarray, bf: np.ndarray, cylinders, device: str,
                 eps: float, search: str | None = None, dtype: torch.dtype = torch.float32, candidates: int = CANDIDATES) -> None:
        import igl
        import scipy.sparse as sp

        from tailor_warp import kernels as K

        tdev = torch.device(device)
        self.device, self.dtype, self.eps = tdev, dtype, eps
        self.search = search or ("tree" if tdev.type == "cpu" else "torch")
        self.system = K.poisson_system(gv, gf, device, dtype)  # the factor the Warp side uses
        nf = len(gf)
        # igl.grad rows are [all x; all y; all z]; NJF reorders them per face: row 3f + d
        g = igl.grad(np.asarray(gv, dtype=np.float64), np.asarray(gf, dtype=np.int64)).tocoo()
        face, axis = g.row % nf, g.row // nf
        g = sp.csr_matrix((g.data, (3 * face + axis, g.col)), shape=(3 * nf, len(gv)))
        mass = np.repeat(igl.doublearea(gv, gf) / 2.0, 3)
        self.rhs_op = _torch_sparse(g.T @ sp.diags(mass), tdev)  # V x 3F, float64
        self.grad_op = _torch_sparse(g, tdev)
        adjacency = igl.adjacency_matrix(np.asarray(gf, dtype=np.int64)).astype(np.float64)
        uniform = sp.diags(1.0 / np.asarray(adjacency.sum(1)).ravel()) @ adjacency - sp.eye(len(gv))
        self.lap_op = _torch_sparse(uniform, tdev, dtype)
        tt, _ = igl.triangle_triangle_adjacency(np.asarray(gf, dtype=np.int64))
        f_ids = np.repeat(np.arange(nf), 3)
        other = tt.ravel()
        keep = other > f_ids  # each shared edge once; -1 marks a boundary edge
        self.pairs = torch.as_tensor(np.stack([f_ids[keep], other[keep]], 1), device=tdev)
        self.faces = torch.as_tensor(np.asarray(gf), dtype=torch.long, device=tdev)
        self.template = torch.as_tensor(np.asarray(gv, dtype=np.float64), device=tdev)
        self.closest = ClosestPoints(bv, bf, self.search, tdev, dtype, candidates)
        self.ends, self.dirs, self.radii = (torch.as_tensor(a, dtype=dtype, device=tdev) for a in (cylinders.ends, cylinders.directions, cylinders.radii))
        system = self.system

        class Solve(torch.autograd.Function):
            @staticmethod
            def forward(ctx, rhs):
                return system.solve(rhs)

            @staticmethod
            def backward(ctx, grad):
                return system.solve(grad.contiguous())

        self._solve = Solve.apply

    def initial_jacobians(self) -> torch.Tensor:
        """J = G V of the template, (F, 3 coords, 3 dirs)."""
        nf = len(self.faces)
        return torch.sparse.mm(self.grad_op, self.template).reshape(nf, 3, 3).transpose(1, 2).to(self.dtype).contiguous()

    def vertices(self, jac: torch.Tensor) -> torch.Tensor:
        """The Poisson solve: per-face rows (3F, 3 coords) as in NJF, component centroids kept."""
        system = self.system
        rhs = torch.sparse.mm(self.rhs_op, jac.transpose(1, 2).reshape(-1, 3).double())
        phi = self._solve(rhs)
        return (phi + (system.centroids - system.component_means(phi))[system.components]).to(self.dtype)

    def sample(self, v: torch.Tensor, n: int, seed: int) -> torch.Tensor:
        """n area-weighted surface samples of ``v``, differentiable in ``v``."""
        tri = v[self.faces]
        area = torch.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], dim=1).detach().norm(dim=1)
        generator = torch.Generator(device=self.device).manual_seed(seed)
        face_ids = torch.multinomial(area, n, replacement=True, generator=generator)
        r1, r2 = torch.rand(2, n, device=self.device, generator=generator, dtype=v.dtype)
        s = r1.sqrt()
        return self.points_at(v, face_ids, torch.stack([1 - s, s * (1 - r2), s * r2], 1))

    def points_at(self, v: torch.Tensor, face_ids: torch.Tensor, barycentrics: torch.Tensor) -> torch.Tensor:
        return (barycentrics.to(v.dtype)[:, :, None] * v[self.faces[face_ids.long()]]).sum(1)

    def losses(self, v: torch.Tensor, points: torch.Tensor) -> dict[str, Callable[[], torch.Tensor]]:
        """The five unweighted terms as callables, each building its own autograd graph."""

        def collision():
            return torch.relu(self.eps - self.closest.signed_distance(points)).mean()

        def blocking():
            rel = points[:, None, :] - self.ends[None]
            depth = (rel * self.dirs[None]).sum(-1)
            radial = (rel - depth[..., None] * self.dirs[None]).norm(dim=-1)
            return (depth * ((depth > 0) & (radial < self.radii[None]))).sum(1).mean()

        def symmetry():
            nn = mirror_neighbours(points, self.search)
            mirrored = points * torch.tensor([-1.0, 1.0, 1.0], dtype=points.dtype, device=points.device)
            return 2.0 * ((mirrored - points[nn]) ** 2).sum(1).mean()

        def laplacian():
            return (torch.sparse.mm(self.lap_op, v) ** 2).sum(1).mean()

        def normal():
            tri = v[self.faces]
            unit = torch.nn.functional.normalize(torch.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0], dim=1), dim=1)
            return (1 - (unit[self.pairs[:, 0]] * unit[self.pairs[:, 1]]).sum(1)).mean()

        return {"collision": collision, "blocking": blocking, "symmetry": symmetry, "laplacian": laplacian, "normal": normal}


def _torch_sparse(matrix, device: torch.device, dtype: torch.dtype = torch.float64) -> torch.Tensor:
    coo = matrix.tocoo()
    indices = torch.as_tensor(np.stack([coo.row, coo.col]), dtype=torch.long)
    values = torch.as_tensor(coo.data, dtype=dtype)
    return torch.sparse_coo_tensor(indices, values, coo.shape, device=device, check_invariants=False).coalesce()
