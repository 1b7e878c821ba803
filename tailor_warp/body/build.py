"""``build_body``: a ``BodySpec`` in, a rest-pose ``Body`` out."""

from __future__ import annotations

from tailor_warp.body.human import resolve_phenotypes
from tailor_warp.body.landmarks import scalp_vertices, skeletal_landmarks
from tailor_warp.body.measurements import body_measurements
from tailor_warp.body.model import anny_topology, rest_pose
from tailor_warp.errors import InvalidMeshError
from tailor_warp.joints import dominant_in, subtree
from tailor_warp.spec import BodySpec
from tailor_warp.types import Body, Skeleton


def build_body(spec: BodySpec | None = None) -> Body:
    """The rest-pose body for ``spec`` (an average 30-year-old adult when None or empty).

    The Anny model is built on the first call in a process and reused afterwards.
    """
    spec = spec or BodySpec()
    topology = anny_topology()
    phenotypes = resolve_phenotypes(spec, topology.local_change_labels)
    vertices, rest_world = rest_pose(phenotypes, spec.local_changes)
    skeleton = Skeleton(joint_names=list(topology.joint_names), parents=topology.parents.copy(), rest_world=rest_world)

    skin_joints = topology.skin_joints
    is_arm = dominant_in(skin_joints, subtree(skeleton, "upperarm01_L") | subtree(skeleton, "upperarm01_R"))
    limbs = (
        subtree(skeleton, "clavicle_L") | subtree(skeleton, "clavicle_R")
        | subtree(skeleton, "upperleg01_L") | subtree(skeleton, "upperleg01_R")
        | subtree(skeleton, "neck01")
    )
    is_torso = ~dominant_in(skin_joints, limbs)
    marks = skeletal_landmarks(vertices, skeleton, skin_joints)
    try:
        measurements, levels = body_measurements(vertices, topology.faces, is_arm, is_torso, marks)
    except ValueError as exc:  # an extreme local change can fold the torso beyond measuring
        raise InvalidMeshError(f"body cannot be measured ({exc}): the phenotypes or local changes fold the torso; use milder values") from None
    marks.update(levels)
    return Body(
        vertices=vertices,
        faces=topology.faces.copy(),
        uv=topology.uv.copy(),
        uv_faces=topology.uv_faces.copy(),
        skeleton=skeleton,
        skin_joints=skin_joints.copy(),
        skin_weights=topology.skin_weights.copy(),
        landmarks=marks,
        scalp=scalp_vertices(vertices, skeleton, skin_joints, marks),
        measurements=measurements,
        phenotypes=phenotypes,
        spec=spec,
    )

