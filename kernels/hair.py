"""Strand growth as Warp kernels (CPU and CUDA): guides, children, and the collision pass.

One thread per strand; a strand's points are made in order, root first, because each point
depends on the one before it. Every point is pushed out of the body after it is made, the way
grooming tools shrinkwrap curves out of the skin: a point closer to the surface than the strand's
clearance (or inside) moves to the closest surface point plus the clearance along the outward
direction. Garments are open sheets, so they push one way only: a point behind a garment face
(on the body's side of it) or too close in front moves out along the face's outward normal,
provided its closest point lies on the face's interior (not past a hem or a neck edge, where hair
legitimately passes by the garment's border).

Guides of styles that keep the face clear are moved sideways out of a box in front of the face
(below the brows, in front of the cheeks), as hair tucked behind the ears. Gathered styles steer
their guides: ``GATHER_PONYTAIL`` and ``GATHER_BRAIDS`` steer toward a tie
point and then fall from it (braids also weave about a shared braid axis), ``GATHER_BUN`` steers
to the tie and then coils around a bun centre behind it.

Randomness (children's frizz) comes from Warp's counter-based RNG seeded per strand, so the same
seed gives the same groom on every device.
"""

from __future__ import annotations

import warp as wp

from tailor_warp.kernels.collision import MAX_QUERY_DISTANCE, inside_by_rays

GATHER_NONE = 0
GATHER_PONYTAIL = 1
GATHER_BUN = 2
GATHER_BRAIDS = 3

TIE_RADIUS = 0.012  # a strand closer than this to its tie point is gathered
BRAID_PERIOD = 0.045  # metres of braid per weave cycle
BRAID_WIDTH = 0.012  # half-width of the weave across the braid
BRAID_DEPTH = 0.005  # half-depth of the weave through the braid
CURL_RAMP = 0.015  # metres from the root over which a curl's radius grows in
NEAR_BOUND = 0.02  # closest points are searched this far; a point farther away is tested for inside
BORDER_SLACK = 0.002  # a point this far behind a garment's plane beside its border is pushed in front of it


@wp.func
def pushed_out_of_body(mesh: wp.uint64, p: wp.vec3, clearance: float) -> wp.vec3:
    """``p`` moved to ``clearance`` outside the closed body mesh when it is closer or inside."""
    q = wp.mesh_query_point_sign_normal(mesh, p, NEAR_BOUND + clearance)
    if not q.result and inside_by_rays(mesh, p):  # deep inside: search the whole body
        q = wp.mesh_query_point_sign_normal(mesh, p, MAX_QUERY_DISTANCE)
    if q.result:
        c = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
        offset = p - c
        distance = wp.length(offset)
        if q.sign * distance < clearance:
            n = wp.mesh_eval_face_normal(mesh, q.face)
            if distance > 1.0e-7:
                n = offset / distance * q.sign
            return c + n * clearance
    return p


@wp.func
def pushed_out_of_sheet(mesh: wp.uint64, flip: wp.array(dtype=wp.float32), p: wp.vec3, clearance: float,
                        band: float) -> wp.vec3:
    """``p`` moved to ``clearance`` in front of an open sheet (a garment) when it is behind it."""
    q = wp.mesh_query_point_no_sign(mesh, p, band)
    if q.result:
        c = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
        n = wp.mesh_eval_face_normal(mesh, q.face) * flip[q.face]
        offset = p - c
        height = wp.dot(offset, n)
        distance = wp.length(offset)
        # not beside the border: a point past a hem or neck edge (offset along the sheet) passes by it,
        # unless it lies within BORDER_SLACK behind the sheet's plane there (hair over a collar's
        # edge, otherwise left a fraction of a millimetre under it)
        if height < clearance and (wp.abs(height) >= 0.1 * distance or height > -BORDER_SLACK):
            return p + n * (clearance - height)
    return p


@wp.func
def collided(body: wp.uint64, inner: wp.uint64, sheet: wp.uint64, flip: wp.array(dtype=wp.float32), has_sheet: int,
             p: wp.vec3, clearance: float, sheet_clearance: float, band: float) -> wp.vec3:
    q = p
    for _round in range(6):  # in a crease, leaving one face can enter the next: repeat while moving
        before = q
        q = pushed_out_of_body(body, q, clearance)
        q = pushed_out_of_body(inner, q, clearance)  # eyeballs and tongue, where the skin is open
        if has_sheet != 0:
            q = pushed_out_of_sheet(sheet, flip, q, sheet_clearance, band)
        if wp.length(q - before) < 1.0e-7:
            return q
    return pushed_out_of_body(body, q, clearance)


@wp.func
def beside_the_face(p: wp.vec3, face_min: wp.vec3, face_max: wp.vec3) -> wp.vec3:
    """``p`` moved sideways out of the box in front of the face (hair tucked behind the ears);
    an empty box (min above max) keeps every point."""
    if p[0] > face_min[0] and p[0] < face_max[0] and p[1] > face_min[1] and p[1] < face_max[1] and p[2] > face_min[2]:
        if p[0] >= 0.0:
            return wp.vec3(face_max[0], p[1], p[2])
        return wp.vec3(face_min[0], p[1], p[2])
    return p


@wp.func
def turned_toward(d: wp.vec3, target: wp.vec3, amount: float) -> wp.vec3:
    return wp.normalize(d + amount * target)


@wp.kernel
def grow_guides(
    body: wp.uint64,
    inner: wp.uint64,
    sheet: wp.uint64,
    flip: wp.array(dtype=wp.float32),
    has_sheet: int,
    roots: wp.array(dtype=wp.vec3),
    directions: wp.array(dtype=wp.vec3),
    lengths: wp.array(dtype=wp.float32),
    clearances: wp.array(dtype=wp.float32),
    droop: float,
    sheet_band: float,
    gather: int,
    tie_of: wp.array(dtype=wp.int32),
    ties: wp.array(dtype=wp.vec3),
    tail: wp.vec3,
    face_min: wp.vec3,
    face_max: wp.vec3,
    coil_radius: wp.array(dtype=wp.float32),
    weave_phase: wp.array(dtype=wp.float32),
    points: wp.array2d(dtype=wp.vec3),
):
    """Grow each strand from its root segment by segment: steer, droop, step, push out."""
    i = wp.tid()
    segments = points.shape[1] - 1
    step = lengths[i] / float(segments)
    gravity = wp.vec3(0.0, -1.0, 0.0)
    clearance = clearances[i]
    p = roots[i]
    d = directions[i]
    points[i, 0] = p
    tied = wp.int32(0)
    tie = wp.vec3(0.0)
    axis = wp.vec3(0.0)  # braid axis point, shared by every strand of a braid
    axis_d = tail
    braid_arc = wp.float32(0.0)
    if gather != GATHER_NONE:
        tie = ties[tie_of[i]]
    for s in range(1, segments + 1):
        if gather != GATHER_NONE and tied == 0:
            to_tie = tie - p
            if wp.length(to_tie) < TIE_RADIUS:
                tied = 1
                d = tail
                axis = tie
            else:
                d = turned_toward(d, wp.normalize(to_tie), 0.6)
        if tied != 0 and gather == GATHER_BUN:
            centre = tie + tail * 0.045
            around = wp.cross(tail, p - centre)
            radial = centre + wp.normalize(p - centre) * coil_radius[i] - p
            d = wp.normalize(wp.normalize(around) + 2.0 * radial / coil_radius[i] + 0.15 * tail)
        else:
            d = wp.normalize(d + gravity * (droop * step))
        if tied != 0 and gather == GATHER_BRAIDS:
            axis_d = wp.normalize(axis_d + gravity * (30.0 * step))
            axis = collided(body, inner, sheet, flip, has_sheet, axis + axis_d * step, clearance + BRAID_WIDTH,
                            clearance + BRAID_WIDTH, sheet_band)
            braid_arc += step
            phase = 6.283185307 * braid_arc / BRAID_PERIOD + weave_phase[i]
            across = wp.normalize(wp.cross(axis_d, wp.vec3(0.0, 0.0, 1.0)))
            through = wp.cross(across, axis_d)
            taper = 1.0 - 0.5 * wp.min(braid_arc / 0.4, 1.0)
            p_new = axis + taper * (BRAID_WIDTH * wp.sin(phase) * across + BRAID_DEPTH * wp.sin(2.0 * phase) * through)
        else:
            p_new = p + d * step
        p_new = beside_the_face(p_new, face_min, face_max)
        p_new = collided(body, inner, sheet, flip, has_sheet, p_new, clearance, clearance, sheet_band)
        moved = p_new - p
        if wp.length(moved) > 1.0e-9 and not (tied != 0 and gather == GATHER_BRAIDS):
            d = wp.normalize(moved)
        p = p_new
        points[i, s] = p


@wp.func
def guide_point(guides: wp.array2d(dtype=wp.vec3), arcs: wp.array2d(dtype=wp.float32), g: int, arc: float) -> wp.vec3:
    """The point ``arc`` metres along guide ``g`` (its last point beyond its end)."""
    n = guides.shape[1]
    lo = wp.int32(0)
    hi = n - 1
    if arc >= arcs[g, hi]:
        return guides[g, hi]
    while hi - lo > 1:  # binary search in the cumulative arc lengths
        mid = (lo + hi) // 2
        if arcs[g, mid] <= arc:
            lo = mid
        else:
            hi = mid
    span = arcs[g, hi] - arcs[g, lo]
    f = wp.float32(0.0)
    if span > 1.0e-12:
        f = (arc - arcs[g, lo]) / span
    return guides[g, lo] * (1.0 - f) + guides[g, hi] * f


@wp.func
def polyline_stretch(radius: float, period: float, step: float) -> float:
    """Length of a helix polyline over its axis length, sampled every ``step`` metres of axis."""
    half_angle = 3.141592653589793 * step / period
    chord = 2.0 * radius * wp.sin(half_angle) / step
    return wp.sqrt(1.0 + chord * chord)


@wp.func
def curl_axis_length(length: float, radius: float, period: float, count: int) -> float:
    """The curl axis length whose helix polyline of ``count`` points (radius growing in over
    ``CURL_RAMP``) is ``length`` long: two fixed-point rounds of the polyline's own stretch."""
    if period <= 0.0 or radius <= 0.0:
        return length
    axis = length
    for _round in range(3):
        step = axis / float(count - 1)
        full = polyline_stretch(radius, period, step)
        ramped = wp.float32(0.0)  # mean stretch while the radius grows from 0 to full
        for j in range(8):
            ramped += polyline_stretch(radius * (float(j) + 0.5) / 8.0, period, step) / 8.0
        ramp = wp.min(CURL_RAMP, axis)
        axis = (length - ramp * ramped) / full + ramp
    return axis


@wp.kernel
def interpolate_children(
    body: wp.uint64,
    inner: wp.uint64,
    sheet: wp.uint64,
    flip: wp.array(dtype=wp.float32),
    has_sheet: int,
    guides: wp.array2d(dtype=wp.vec3),
    guide_arcs: wp.array2d(dtype=wp.float32),
    roots: wp.array(dtype=wp.vec3),
    normals: wp.array(dtype=wp.vec3),
    nearest: wp.array2d(dtype=wp.int32),
    weights: wp.array2d(dtype=wp.float32),
    lengths: wp.array(dtype=wp.float32),
    curl_radius: wp.array(dtype=wp.float32),
    curl_period: wp.array(dtype=wp.float32),
    curl_phase: wp.array(dtype=wp.float32),
    face_min: wp.vec3,
    face_max: wp.vec3,
    clump: float,
    rope_radius: float,
    frizz: float,
    clearance: float,
    sheet_band: float,
    seed: int,
    points: wp.array2d(dtype=wp.vec3),
):
    """Each child: the weighted guides' shape carried to its root, pulled toward its nearest guide
    toward the tip (clumping), wound about that centreline (curl), frizzed, pushed out."""
    c = wp.tid()
    count = points.shape[1]
    k_count = nearest.shape[1]
    root = roots[c]
    radius = curl_radius[c]
    period = curl_period[c]
    axis_length = curl_axis_length(lengths[c], radius, period, count)
    state = wp.rand_init(seed, c)
    drift = wp.vec3(wp.randn(state), wp.randn(state), wp.randn(state))
    drift_b = 0.5 * wp.vec3(wp.randn(state), wp.randn(state), wp.randn(state))
    phase_frizz = 6.283185307 * wp.randf(state)
    g0 = nearest[c, 0]
    blended_root = wp.vec3(0.0)
    for k in range(k_count):
        blended_root += weights[c, k] * guides[nearest[c, k], 0]
    rel = root - blended_root
    rel0 = root - guides[g0, 0]
    rope = rel0
    if rope_radius > 0.0 and wp.length(rel0) > 1.0e-9:
        rope = wp.normalize(rel0) * wp.min(wp.length(rel0), rope_radius)
    u = wp.normalize(wp.cross(normals[c], wp.vec3(0.0137, 1.0, 0.0291)))
    previous = root
    points[c, 0] = root
    for s in range(1, count):
        arc = axis_length * float(s) / float(count - 1)
        t = float(s) / float(count - 1)
        centre = rel
        for k in range(k_count):
            centre += weights[c, k] * guide_point(guides, guide_arcs, nearest[c, k], arc)
        if clump > 0.0:
            near = guide_point(guides, guide_arcs, g0, arc)
            pull = clump * t
            if rope_radius > 0.0:
                pull = clump * wp.min(arc / 0.02, 1.0)
                near = near + rope
            else:
                near = near + rel0 * (1.0 - clump)
            centre = centre * (1.0 - pull) + near * pull
        tangent = centre - previous
        if wp.length(tangent) > 1.0e-9:
            tangent = wp.normalize(tangent)
            u = u - wp.dot(u, tangent) * tangent  # parallel transport of the curl frame
            if wp.length(u) < 1.0e-6:
                u = wp.cross(tangent, wp.vec3(0.0137, 1.0, 0.0291))
            u = wp.normalize(u)
        v = wp.cross(tangent, u)
        q = centre
        if period > 0.0:  # the curl's axis keeps a radius off the skin, so the helix is not flattened on it
            theta = curl_phase[c] + 6.283185307 * arc / period
            ramp = wp.min(arc / CURL_RAMP, 1.0)
            q = collided(body, inner, sheet, flip, has_sheet, centre, clearance + radius * ramp, clearance + radius * ramp,
                         sheet_band)
            q = q + radius * ramp * (wp.cos(theta) * u + wp.sin(theta) * v)
        if frizz > 0.0:  # smooth: a strand's own drift that grows toward the tip, plus a slow wobble
            wobble = wp.sin(6.283185307 * t * 1.5 + phase_frizz)
            q = q + (frizz * t) * (drift + wobble * drift_b)
        previous = centre
        q = beside_the_face(q, face_min, face_max)
        points[c, s] = collided(body, inner, sheet, flip, has_sheet, q, clearance, clearance, sheet_band)


@wp.kernel
def collide_points(
    body: wp.uint64,
    inner: wp.uint64,
    sheet: wp.uint64,
    flip: wp.array(dtype=wp.float32),
    has_sheet: int,
    clearance: float,
    sheet_band: float,
    points: wp.array2d(dtype=wp.vec3),
):
    """The final pass: every point but the roots pushed out of the body and behind no garment."""
    c, s = wp.tid()
    if s > 0:
        points[c, s] = collided(body, inner, sheet, flip, has_sheet, points[c, s], clearance, clearance, sheet_band)


@wp.func
def resample(points: wp.array2d(dtype=wp.vec3), c: int, target: float, out: wp.array2d(dtype=wp.vec3)) -> float:
    """Strand ``c`` resampled at even arc steps of ``target`` metres in all into ``out``: the tip cut
    where the length is reached, or extended along the last segment where the strand is shorter.
    Returns the resampled polyline's own length."""
    count = points.shape[1]
    total = wp.float32(0.0)
    for s in range(1, count):
        total += wp.length(points[c, s] - points[c, s - 1])
    j = wp.int32(1)
    walked = wp.float32(0.0)  # arc length at points[c, j - 1]
    out[c, 0] = points[c, 0]
    made = wp.float32(0.0)
    for s in range(1, count):
        arc = target * float(s) / float(count - 1)
        if arc >= total:
            a = points[c, count - 2]
            b = points[c, count - 1]
            d = b - a
            if wp.length(d) > 1.0e-12:
                d = wp.normalize(d)
            out[c, s] = b + d * (arc - total)
        else:
            segment = wp.length(points[c, j] - points[c, j - 1])
            while walked + segment < arc and j < count - 1:
                walked += segment
                j += 1
                segment = wp.length(points[c, j] - points[c, j - 1])
            f = wp.float32(0.0)
            if segment > 1.0e-12:
                f = wp.min((arc - walked) / segment, 1.0)
            out[c, s] = points[c, j - 1] * (1.0 - f) + points[c, j] * f
        made += wp.length(out[c, s] - out[c, s - 1])
    return made


@wp.kernel
def trimmed_to_length(points: wp.array2d(dtype=wp.vec3), lengths: wp.array(dtype=wp.float32),
                      out: wp.array2d(dtype=wp.vec3)):
    """Each strand resampled to its target length (Blender's Trim / Resample): evenly spaced points
    along its own polyline, then every segment scaled by one factor so the polyline itself is the
    target long. The chords between resampled points cut a coil's corners (a bun's strands came out
    up to 10 % short at 45 points), and no arc step fixes that: which corners a step cuts changes
    with the step, so the chords' sum jumps about by a few percent as the step grows."""
    c = wp.tid()
    made = resample(points, c, lengths[c], out)
    if made > 1.0e-9:
        scale = lengths[c] / made
        old = out[c, 0]
        for s in range(1, points.shape[1]):
            here = out[c, s]
            out[c, s] = out[c, s - 1] + (here - old) * scale
            old = here


# Poisson-disk roots: a maximal set of candidates no two closer than the disk radius, found by
# Luby's rounds with fixed ranks. A candidate is kept once no undecided candidate within the radius
# ranks before it, and dropped once a kept one lies within the radius. That is exactly the set that
# dart throwing in rank order keeps (the lexicographically first maximal set), so the result
# depends on the ranks alone, not on the device or thread order; with random ranks it takes a few
# tens of rounds (Blelloch, Fineman and Shun 2012, "Greedy sequential maximal independent set and
# matching are parallel on average").
DISK_UNDECIDED = 0
DISK_KEPT = 1
DISK_DROPPED = 2


@wp.kernel
def disk_first_in_rank(grid: wp.uint64, points: wp.array(dtype=wp.vec3), rank: wp.array(dtype=wp.int32), radius: float,
                       state: wp.array(dtype=wp.int32), first: wp.array(dtype=wp.int32)):
    """``first[i]`` = 1 for each undecided candidate that no undecided candidate within ``radius`` ranks before."""
    i = wp.tid()
    first[i] = 0
    if state[i] != DISK_UNDECIDED:
        return
    p = points[i]
    query = wp.hash_grid_query(grid, p, radius)
    j = int(0)
    alone = int(1)
    while wp.hash_grid_query_next(query, j):
        if rank[j] < rank[i] and state[j] == DISK_UNDECIDED and wp.length(points[j] - p) < radius:
            alone = 0
            break
    first[i] = alone


@wp.kernel
def disk_decide(grid: wp.uint64, points: wp.array(dtype=wp.vec3), radius: float, first: wp.array(dtype=wp.int32),
                state: wp.array(dtype=wp.int32), undecided: wp.array(dtype=wp.int32)):
    """Keep this round's first candidates, drop every undecided one within ``radius`` of them, and
    count those still undecided."""
    i = wp.tid()
    if state[i] != DISK_UNDECIDED:
        return
    if first[i] != 0:
        state[i] = DISK_KEPT
        return
    p = points[i]
    query = wp.hash_grid_query(grid, p, radius)
    j = int(0)
    covered = int(0)
    while wp.hash_grid_query_next(query, j):
        if first[j] != 0 and wp.length(points[j] - p) < radius:
            covered = 1
            break
    if covered != 0:
        state[i] = DISK_DROPPED
    else:
        wp.atomic_add(undecided, 0, 1)


@wp.kernel
def shape_similar_weights(guides: wp.array2d(dtype=wp.vec3), nearest: wp.array2d(dtype=wp.int32), scale: float,
                          weights: wp.array2d(dtype=wp.float32)):
    """Blend weights that fade guides whose shape differs from the nearest guide's (HAAR's "mixed"
    interpolation): each weight times exp(-(d / scale)^2), d the mean distance between the two
    guides' points once both roots are moved together, then normalised. A child between a guide
    falling in front of the shoulder and one falling behind it follows its nearest guide instead of
    cutting through the shoulder between them."""
    c = wp.tid()
    g0 = nearest[c, 0]
    count = guides.shape[1]
    total = wp.float32(0.0)
    for k in range(nearest.shape[1]):
        g = nearest[c, k]
        differ = wp.float32(0.0)
        for j in range(count):
            differ += wp.length((guides[g, j] - guides[g, 0]) - (guides[g0, j] - guides[g0, 0]))
        differ = differ / (float(count) * scale)
        w = weights[c, k] * wp.exp(-differ * differ)
        weights[c, k] = w
        total += w
    for k in range(nearest.shape[1]):
        weights[c, k] = weights[c, k] / total


@wp.kernel
def deepest_inside(points: wp.array(dtype=wp.vec3), closest: wp.array(dtype=wp.vec3), signs: wp.array(dtype=wp.float32),
                   depth: wp.array(dtype=wp.float32)):
    """``depth[0]``: the largest depth of any point inside the body, from a closest-point query's
    closest points and signs (-1 inside)."""
    i = wp.tid()
    if signs[i] < 0.0:
        wp.atomic_max(depth, 0, wp.length(points[i] - closest[i]))
