"""Binary glTF 2.0 (.glb): the animated body.

**Nodes.** Node 0, ``world``, holds the axis change from the planner's world frame (z up)
to glTF's (y up): a rotation with ``X_gltf = x``, ``Y_gltf = z``, ``Z_gltf = -y`` (the same
mapping as the BVH export; Blender's glTF importer undoes it, so the body lands in Blender
exactly as in the planner's world). Below it, one node per body of the merged kinematic
tree, named after its URDF link and nested as the tree is (node ``k + 1`` is body ``k``; its
translation and rotation are relative to its parent body). Each body node with collision
shapes has a mesh with one primitive per shape (capsules and hulls, triangulated, in the
body frame). With ``scene=`` the obstacles follow as static nodes under ``world``.

**Animation.** One animation, ``motion``, with a ``translation`` and a ``rotation`` channel
per body node (LINEAR: slerp for rotations, like :meth:`~multiskill.Trajectory.at`),
keyed at the trajectory's own sample times, shifted to start at 0. The nodes' default
transforms are the zero pose.

Written without third-party code: JSON chunk plus one binary buffer.
"""

from __future__ import annotations

import json
import os
import struct
from typing import Any, Dict, List, Optional, Union

import numpy as np

from .._body import Mesh, body_meshes, obstacle_meshes, skeleton, zero_configuration
from .bvh import WORLD_TO_BVH

__all__ = ["write_gltf", "matrix_to_quat_xyzw", "BODY_COLOR", "OBSTACLE_COLOR"]

PathLike = Union[str, "os.PathLike[str]"]

BODY_COLOR = (0.90, 0.55, 0.25, 1.0)
OBSTACLE_COLOR = (0.55, 0.60, 0.68, 1.0)

_FLOAT, _UINT = 5126, 5125
_ARRAY_BUFFER, _ELEMENT_ARRAY_BUFFER = 34962, 34963


def matrix_to_quat_xyzw(R: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) in x, y, z, w order of rotation matrices (..., 3, 3)."""
    R = np.asarray(R, dtype=float)
    m00, m11, m22 = R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]
    # Four candidate formulas; take the numerically largest component's for each matrix.
    t = np.stack([1 + m00 - m11 - m22, 1 - m00 + m11 - m22, 1 - m00 - m11 + m22, 1 + m00 + m11 + m22], axis=-1)
    k = np.argmax(t, axis=-1)
    q = np.empty(R.shape[:-2] + (4,))
    s = np.sqrt(np.maximum(np.take_along_axis(t, k[..., None], axis=-1)[..., 0], 1e-300)) * 2
    c0 = np.stack([0.25 * s, (R[..., 0, 1] + R[..., 1, 0]) / s, (R[..., 0, 2] + R[..., 2, 0]) / s, (R[..., 2, 1] - R[..., 1, 2]) / s], -1)
    c1 = np.stack([(R[..., 0, 1] + R[..., 1, 0]) / s, 0.25 * s, (R[..., 1, 2] + R[..., 2, 1]) / s, (R[..., 0, 2] - R[..., 2, 0]) / s], -1)
    c2 = np.stack([(R[..., 0, 2] + R[..., 2, 0]) / s, (R[..., 1, 2] + R[..., 2, 1]) / s, 0.25 * s, (R[..., 1, 0] - R[..., 0, 1]) / s], -1)
    c3 = np.stack([(R[..., 2, 1] - R[..., 1, 2]) / s, (R[..., 0, 2] - R[..., 2, 0]) / s, (R[..., 1, 0] - R[..., 0, 1]) / s, 0.25 * s], -1)
    q = np.choose(k[..., None], [c0, c1, c2, c3])
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


class _Builder:
    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: List[Dict[str, Any]] = []
        self.accessors: List[Dict[str, Any]] = []

    def add(self, data: np.ndarray, kind: str, component: int, target: Optional[int] = None, minmax: bool = False) -> int:
        raw = np.ascontiguousarray(data, dtype=np.float32 if component == _FLOAT else np.uint32)
        while len(self.blob) % 4:
            self.blob.append(0)
        view: Dict[str, Any] = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": raw.nbytes}
        if target is not None:
            view["target"] = target
        self.blob.extend(raw.tobytes())
        self.views.append(view)
        acc: Dict[str, Any] = {"bufferView": len(self.views) - 1, "componentType": component, "count": int(raw.shape[0]), "type": kind}
        if minmax:
            flat = raw.reshape(raw.shape[0], -1)
            acc["min"] = [float(v) for v in flat.min(axis=0)]
            acc["max"] = [float(v) for v in flat.max(axis=0)]
        self.accessors.append(acc)
        return len(self.accessors) - 1

    def primitive(self, m: Mesh, material: int) -> Dict[str, Any]:
        pos = self.add(m.vertices, "VEC3", _FLOAT, _ARRAY_BUFFER, minmax=True)
        nrm = self.add(m.normals(), "VEC3", _FLOAT, _ARRAY_BUFFER)
        idx = self.add(m.faces.reshape(-1), "SCALAR", _UINT, _ELEMENT_ARRAY_BUFFER, minmax=True)
        return {"attributes": {"POSITION": pos, "NORMAL": nrm}, "indices": idx, "material": material, "mode": 4}


def _trs(T: np.ndarray) -> Dict[str, Any]:
    return {"translation": [float(v) for v in T[:3, 3]], "rotation": [float(v) for v in matrix_to_quat_xyzw(T[:3, :3])]}


def write_gltf(traj, path: PathLike, scene=None) -> None:
    """Writes trajectory ``traj`` as a .glb file (conventions: this module's docstring);
    ``scene``: also write its obstacles, as static nodes."""
    h = traj.humanoid
    sk = skeleton(h)
    nb = len(sk.bodies)
    b = _Builder()
    materials = [
        {"name": "body", "pbrMetallicRoughness": {"baseColorFactor": list(BODY_COLOR), "metallicFactor": 0.0, "roughnessFactor": 0.8}},
        {"name": "obstacle", "pbrMetallicRoughness": {"baseColorFactor": list(OBSTACLE_COLOR), "metallicFactor": 0.0, "roughnessFactor": 0.9}},
    ]
    meshes_json: List[Dict[str, Any]] = []
    bm = body_meshes(h)
    children = sk.children

    P0 = h.fk(zero_configuration(h))
    T0 = [np.asarray(P0[n]) for n in sk.bodies]
    world_rot = matrix_to_quat_xyzw(WORLD_TO_BVH)
    nodes: List[Dict[str, Any]] = [{"name": "world", "rotation": [float(v) for v in world_rot], "children": [1]}]
    for k, name in enumerate(sk.bodies):
        local = T0[k] if k == 0 else np.linalg.inv(T0[sk.parent[k]]) @ T0[k]
        node: Dict[str, Any] = {"name": name, **_trs(local)}
        if children[k]:
            node["children"] = [c + 1 for c in children[k]]
        if bm.get(name):
            meshes_json.append({"name": name, "primitives": [b.primitive(m, 0) for m in bm[name]]})
            node["mesh"] = len(meshes_json) - 1
        nodes.append(node)
    if scene is not None:
        for m in obstacle_meshes(scene):
            meshes_json.append({"name": m.name, "primitives": [b.primitive(m, 1)]})
            nodes.append({"name": m.name, "mesh": len(meshes_json) - 1})
            nodes[0]["children"].append(len(nodes) - 1)

    # Animation: local transforms of every body at every sample.
    P = h.fk_batch(traj.Q, frames=list(sk.bodies))  # (T, nb, 4, 4)
    parent = np.array([max(p, 0) for p in sk.parent])
    inv_parent = np.linalg.inv(P[:, parent])
    local = np.einsum("tbij,tbjk->tbik", inv_parent, P)
    local[:, 0] = P[:, 0]
    quats = matrix_to_quat_xyzw(local[:, :, :3, :3])  # (T, nb, 4)
    # Keep consecutive quaternions in one hemisphere so LINEAR interpolation takes the short way.
    for t in range(1, len(quats)):
        flip = np.sum(quats[t] * quats[t - 1], axis=1) < 0
        quats[t, flip] *= -1
    times = (traj.times - traj.start_time).astype(np.float32)
    t_acc = b.add(times, "SCALAR", _FLOAT, minmax=True)
    samplers: List[Dict[str, Any]] = []
    channels: List[Dict[str, Any]] = []
    for k in range(nb):
        tr = b.add(local[:, k, :3, 3], "VEC3", _FLOAT)
        ro = b.add(quats[:, k], "VEC4", _FLOAT)
        for out, prop in ((tr, "translation"), (ro, "rotation")):
            samplers.append({"input": t_acc, "output": out, "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": k + 1, "path": prop}})

    while len(b.blob) % 4:
        b.blob.append(0)
    doc = {
        "asset": {"version": "2.0", "generator": "multiskill"},
        "scene": 0,
        "scenes": [{"name": h.name, "nodes": [0]}],
        "nodes": nodes,
        "meshes": meshes_json,
        "materials": materials,
        "animations": [{"name": "motion", "samplers": samplers, "channels": channels}],
        "buffers": [{"byteLength": len(b.blob)}],
        "bufferViews": b.views,
        "accessors": b.accessors,
        "extras": {"model": h.name, "bodies": list(sk.bodies), "skills": traj.skills},
    }
    js = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    js += b" " * (-len(js) % 4)
    total = 12 + 8 + len(js) + 8 + len(b.blob)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A))
        f.write(js)
        f.write(struct.pack("<II", len(b.blob), 0x004E4942))
        f.write(bytes(b.blob))
