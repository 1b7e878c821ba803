"""Area-weighted surface samples with barycentric coordinates, differentiable in vertex positions.

The draw (which face, which barycentrics) is discrete and redrawn on every call from a seed with
Warp's counter-based RNG, so the same seed gives the same samples on the CPU and on CUDA (up to
the rounding of the area CDF, which can move a draw that lands on a face boundary). The seed
is read from a device array, so a CUDA graph that advances it on the device draws fresh samples on
every replay. The
points are a linear function of the vertices given the draw; that is what carries the gradient.
"""


import functools

import warp as wp


@functools.cache
def sampling_kernels(scalar: type) -> tuple[wp.Kernel, wp.Kernel, wp.Kernel]:
    """(face_areas, draw_samples, interpolate) Warp kernels for ``scalar`` vertices."""
    vec3 = wp.types.vector(3, scalar)

    @wp.kernel(module="unique")
    def face_areas(vertices: wp.array(dtype=vec3), faces: wp.array(dtype=wp.vec3i), areas: wp.array(dtype=wp.float32)):
        f = wp.tid()
        tri = faces[f]
        n = wp.cross(vertices[tri[1]] - vertices[tri[0]], vertices[tri[2]] - vertices[tri[0]])
        areas[f] = wp.float32(wp.length(n)) * 0.5

    @wp.kernel(module="unique")
    def draw_samples(
        seed: wp.array(dtype=wp.int32),
        cdf: wp.array(dtype=wp.float32),
        face_ids: wp.array(dtype=wp.int32),
        barycentrics: wp.array(dtype=vec3),
    ):
        i = wp.tid()
        state = wp.rand_init(seed[0], i)
        n = cdf.shape[0]
        target = wp.randf(state) * cdf[n - 1]
        face_ids[i] = wp.min(wp.lower_bound(cdf, target), n - 1)
        # uniform on the triangle: sqrt warps the first coordinate so density is area-uniform
        s = wp.sqrt(wp.randf(state))
        r = wp.randf(state)
        barycentrics[i] = vec3(scalar(1.0 - s), scalar(s * (1.0 - r)), scalar(s * r))

    @wp.kernel(module="unique")
    def interpolate(
        vertices: wp.array(dtype=vec3),
        faces: wp.array(dtype=wp.vec3i),
        face_ids: wp.array(dtype=wp.int32),
        barycentrics: wp.array(dtype=vec3),
        points: wp.array(dtype=vec3),
    ):
        i = wp.tid()
        tri = faces[face_ids[i]]
        b = barycentrics[i]
        points[i] = b[0] * vertices[tri[0]] + b[1] * vertices[tri[1]] + b[2] * vertices[tri[2]]

    return face_areas, draw_samples, interpolate
