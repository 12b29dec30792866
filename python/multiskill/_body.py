"""The body as the exporters and viewers see it: the moving bodies of the merged kinematic
tree with their parents, the frames they carry, and triangle meshes of their collision
shapes and of a scene's obstacles.

Everything here is derived from what the native model already exposes (``frame_names``,
``joint_names``, ``fk``, ``collision_shapes``) plus the URDF's joint list, read only for which
link each joint moves and what its parent link is. Fixed joints are merged the way the core
merges them: a link reached through fixed joints belongs to the moving body above it.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Optional, Sequence, Tuple

import numpy as np

from .errors import ModelError

__all__ = [
    "Skeleton",
    "skeleton",
    "zero_configuration",
    "Mesh",
    "body_meshes",
    "obstacle_meshes",
    "capsule_mesh",
    "sphere_mesh",
    "cylinder_mesh",
    "box_mesh",
    "convex_hull",
    "END_EFFECTORS",
]

#: The four end-effector frames every model has (ARCHITECTURE.md).
END_EFFECTORS = ("left_hand", "right_hand", "left_foot", "right_foot")


def zero_configuration(h) -> np.ndarray:
    """(nq,) the model's zero pose: root at the origin, identity orientation, all joints 0."""
    q = np.zeros(h.nq)
    q[6] = 1.0
    return q


# --- the kinematic tree ------------------------------------------------------------------


@dataclass(frozen=True)
class Skeleton:
    """The merged kinematic tree.

    ``bodies[k]`` is the URDF link of body ``k``: body 0 is the root link, body ``k > 0`` the
    child link of ``joints[k]`` (``joints[0]`` is None; ``joints[k] = h.joint_names[k - 1]``).
    ``parent[k]`` is the index of body ``k``'s parent body (-1 for the root); bodies are in
    depth-first order, so ``parent[k] < k``. ``joint_types[k]`` is ``"revolute"``,
    ``"continuous"`` or ``"prismatic"`` (None for the root); ``axes[k]`` the joint axis (unit,
    in body ``k``'s frame). ``end_frames`` maps each end-effector frame to ``(body index,
    T_body_frame)``.
    """

    bodies: Tuple[str, ...]
    joints: Tuple[Optional[str], ...]
    parent: Tuple[int, ...]
    joint_types: Tuple[Optional[str], ...]
    axes: Tuple[Optional[np.ndarray], ...]
    end_frames: Dict[str, Tuple[int, np.ndarray]]

    @property
    def children(self) -> List[List[int]]:
        """``children[k]``: the child bodies of body ``k``, in order."""
        out: List[List[int]] = [[] for _ in self.bodies]
        for k, p in enumerate(self.parent):
            if p >= 0:
                out[p].append(k)
        return out


def _urdf_path(h) -> Path:
    p = h.urdf_path
    if p is not None:
        return Path(p)
    src = h.source
    name = src.split(":", 1)[1] if ":" in src else h.name
    from .models import builtin_urdf_path

    return builtin_urdf_path(name)


def skeleton(h) -> Skeleton:
    """The merged kinematic tree of humanoid ``h`` (see :class:`Skeleton`)."""
    path = _urdf_path(h)
    try:
        root_el = ET.parse(str(path)).getroot()
    except (OSError, ET.ParseError) as e:  # the core read it already, so this is unexpected
        raise ModelError(f"{path}: cannot read the URDF's joint tree: {e}", model=h.name) from e
    by_child: Dict[str, Tuple[str, str, str, np.ndarray]] = {}
    by_name: Dict[str, Tuple[str, str, str, np.ndarray]] = {}
    for j in root_el.findall("joint"):
        parent_el, child_el = j.find("parent"), j.find("child")
        if parent_el is None or child_el is None:
            continue
        axis_el = j.find("axis")
        axis = np.array([float(v) for v in axis_el.get("xyz", "1 0 0").split()]) if axis_el is not None else np.array([1.0, 0.0, 0.0])
        n = np.linalg.norm(axis)
        rec = (j.get("type", ""), parent_el.get("link", ""), child_el.get("link", ""), axis / n if n > 0 else axis)
        by_child[rec[2]] = rec
        by_name[j.get("name", "")] = rec

    # The root link: the URDF link no joint has as its child (frames follow the URDF's link
    # order, so frame 0 need not be the root).
    links = [l.get("name", "") for l in root_el.findall("link")]
    roots = [l for l in links if l not in by_child]
    if len(roots) != 1:
        raise ModelError(f"{path}: expected one root link, found {roots}", model=h.name)
    root = roots[0]
    bodies: List[str] = [root]
    joints: List[Optional[str]] = [None]
    types: List[Optional[str]] = [None]
    axes: List[Optional[np.ndarray]] = [None]
    for jn in h.joint_names:
        if jn not in by_name:
            raise ModelError(f"{path}: joint {jn!r} of the model is not in the URDF", model=h.name)
        t, _, child, axis = by_name[jn]
        bodies.append(child)
        joints.append(jn)
        types.append(t)
        axes.append(axis)
    index = {b: k for k, b in enumerate(bodies)}

    def body_of_link(link: str) -> int:
        seen = 0
        while link not in index:
            rec = by_child.get(link)
            if rec is None or seen > len(by_child):
                raise ModelError(f"{path}: link {link!r} is not connected to the root {root!r}", model=h.name)
            link = rec[1]
            seen += 1
        return index[link]

    parent = [-1] + [body_of_link(by_name[jn][1]) for jn in h.joint_names]
    for k, p in enumerate(parent):
        if k > 0 and not p < k:
            raise ModelError(f"{path}: bodies are not in depth-first order at {bodies[k]!r}", model=h.name)

    # End-effector frames: the body they are rigidly attached to. They are limb-map frames
    # (a link plus an offset), so find the carrier numerically: the one body whose relative
    # pose to the frame is the same in the zero pose and in two other configurations.
    q0 = zero_configuration(h)
    rng = np.random.default_rng(12345)
    Qs = [q0]
    for _ in range(2):
        q = q0.copy()
        q[7:] = rng.uniform(-1.0, 1.0, h.nq - 7)
        Qs.append(q)
    poses = [h.fk(q) for q in Qs]
    end_frames: Dict[str, Tuple[int, np.ndarray]] = {}
    for f in END_EFFECTORS:
        if f not in poses[0]:
            continue
        found = None
        for k, b in enumerate(bodies):
            rel = [np.linalg.inv(P[b]) @ P[f] for P in poses]
            if all(np.allclose(rel[0], r, atol=1e-9) for r in rel[1:]):
                found = (k, rel[0])
        if found is None:
            raise ModelError(f"frame {f!r} is not rigidly attached to any body", model=h.name)
        end_frames[f] = found
    return Skeleton(tuple(bodies), tuple(joints), tuple(parent), tuple(types), tuple(axes), end_frames)


# --- meshes ------------------------------------------------------------------------------


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: ``vertices`` (n, 3) float, ``faces`` (m, 3) int, counter-clockwise
    seen from outside; ``name`` says what it is."""

    vertices: np.ndarray
    faces: np.ndarray
    name: str = ""

    def transformed(self, T: np.ndarray) -> "Mesh":
        """The mesh with every vertex mapped by the (4, 4) pose ``T``."""
        v = self.vertices @ T[:3, :3].T + T[:3, 3]
        return Mesh(v, self.faces, self.name)

    def normals(self) -> np.ndarray:
        """(n, 3) unit vertex normals (area-weighted face normals summed)."""
        v, f = self.vertices, self.faces
        fn = np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])
        vn = np.zeros_like(v)
        for i in range(3):
            np.add.at(vn, f[:, i], fn)
        n = np.linalg.norm(vn, axis=1, keepdims=True)
        return vn / np.where(n > 0, n, 1.0)


def _frame_from_z(axis: np.ndarray) -> np.ndarray:
    """A rotation whose z column is the unit vector ``axis``."""
    z = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return np.column_stack([x, y, z])


def _lathe(profile: Sequence[Tuple[float, float]], segments: int, caps: bool) -> Tuple[np.ndarray, np.ndarray]:
    """A surface of revolution about z from (radius, z) profile points (bottom to top).
    Profile points of radius 0 become single poles. With ``caps`` the open ends are closed."""
    verts: List[np.ndarray] = []
    rings: List[List[int]] = []
    ang = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    for r, z in profile:
        if r <= 0.0:
            rings.append([len(verts)])
            verts.append(np.array([0.0, 0.0, z]))
        else:
            idx = list(range(len(verts), len(verts) + segments))
            rings.append(idx)
            verts.extend(np.column_stack([r * np.cos(ang), r * np.sin(ang), np.full(segments, z)]))
    faces: List[Tuple[int, int, int]] = []
    for lo, hi in zip(rings[:-1], rings[1:]):
        if len(lo) == 1 and len(hi) == 1:
            continue
        if len(lo) == 1:
            for i in range(segments):
                faces.append((lo[0], hi[(i + 1) % segments], hi[i]))
        elif len(hi) == 1:
            for i in range(segments):
                faces.append((lo[i], lo[(i + 1) % segments], hi[0]))
        else:
            for i in range(segments):
                a, b = lo[i], lo[(i + 1) % segments]
                c, d = hi[i], hi[(i + 1) % segments]
                faces.append((a, b, d))
                faces.append((a, d, c))
    if caps:
        for ring, top in ((rings[0], False), (rings[-1], True)):
            if len(ring) == 1:
                continue
            c = len(verts)
            verts.append(np.array([0.0, 0.0, profile[0][1] if not top else profile[-1][1]]))
            for i in range(segments):
                a, b = ring[i], ring[(i + 1) % segments]
                faces.append((c, a, b) if top else (c, b, a))
    return np.array(verts, dtype=float), np.array(faces, dtype=np.int64)


def capsule_mesh(a, b, radius: float, segments: int = 16, rings: int = 4, name: str = "capsule") -> Mesh:
    """A capsule around the segment ``a``–``b`` (each (3,)) of the given radius."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = b - a
    length = float(np.linalg.norm(d))
    prof: List[Tuple[float, float]] = []
    for i in range(rings + 1):  # bottom hemisphere, pole to equator
        t = -np.pi / 2 + (np.pi / 2) * i / rings
        prof.append((radius * np.cos(t), radius * np.sin(t)))
    for i in range(rings + 1):  # top hemisphere, equator to pole
        t = (np.pi / 2) * i / rings
        prof.append((radius * np.cos(t), length + radius * np.sin(t)))
    prof[0] = (0.0, prof[0][1])
    prof[-1] = (0.0, prof[-1][1])
    v, f = _lathe(prof, segments, caps=False)
    R = _frame_from_z(d) if length > 1e-12 else np.eye(3)
    return Mesh(v @ R.T + a, f, name)


def sphere_mesh(radius: float, center=(0.0, 0.0, 0.0), segments: int = 16, rings: int = 8, name: str = "sphere") -> Mesh:
    """A UV sphere."""
    prof = [(radius * np.cos(t), radius * np.sin(t)) for t in np.linspace(-np.pi / 2, np.pi / 2, rings + 1)]
    prof[0] = (0.0, -radius)
    prof[-1] = (0.0, radius)
    v, f = _lathe(prof, segments, caps=False)
    return Mesh(v + np.asarray(center, dtype=float), f, name)


def cylinder_mesh(radius: float, length: float, axis: str = "z", segments: int = 16, name: str = "cylinder") -> Mesh:
    """A closed cylinder centred on the origin along ``axis`` (``"x"``, ``"y"`` or ``"z"``)."""
    v, f = _lathe([(radius, -length / 2), (radius, length / 2)], segments, caps=True)
    if axis == "y":  # z -> y, keeping a right-handed frame (x, y, z) -> (z, x, y)
        v = v[:, [1, 2, 0]]
    elif axis == "x":
        v = v[:, [2, 0, 1]]
    return Mesh(v, f, name)


def box_mesh(size, name: str = "box") -> Mesh:
    """A box of full extents ``size`` (3,) centred on the origin."""
    hx, hy, hz = (0.5 * np.asarray(size, dtype=float)).tolist()
    v = np.array([[sx * hx, sy * hy, sz * hz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
    # vertex index = 4*ix + 2*iy + iz
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    f = []
    for a, b, c, d in quads:
        f += [(a, b, c), (a, c, d)]
    return Mesh(v, np.array(f, dtype=np.int64), name)


def convex_hull(points) -> np.ndarray:
    """(m, 3) outward-facing triangles (indices into ``points``) of the convex hull of a
    point set (incremental algorithm; for the few hundred points of an obstacle).

    Raises ValueError for fewer than 4 points or a flat set.
    """
    P = np.asarray(points, dtype=float)
    n = len(P)
    if n < 4:
        raise ValueError("a convex hull needs at least 4 points")
    scale = max(float(np.ptp(P, axis=0).max()), 1e-12)
    eps = 1e-9 * scale
    # An initial tetrahedron of well-separated points.
    i0 = int(np.argmin(P[:, 0]))
    i1 = int(np.argmax(np.linalg.norm(P - P[i0], axis=1)))
    d = P[i1] - P[i0]
    i2 = int(np.argmax(np.linalg.norm(np.cross(P - P[i0], d), axis=1)))
    nrm = np.cross(P[i1] - P[i0], P[i2] - P[i0])
    vol = (P - P[i0]) @ nrm
    i3 = int(np.argmax(np.abs(vol)))
    if abs(vol[i3]) <= eps * np.linalg.norm(nrm) or np.linalg.norm(nrm) <= eps * scale:
        raise ValueError("the points are flat: no 3-D convex hull")
    faces = [(i0, i1, i2), (i0, i2, i3), (i0, i3, i1), (i1, i3, i2)] if vol[i3] < 0 else [(i0, i2, i1), (i0, i1, i3), (i0, i3, i2), (i1, i2, i3)]
    centroid = P[[i0, i1, i2, i3]].mean(axis=0)

    def plane(f):
        a, b, c = P[f[0]], P[f[1]], P[f[2]]
        nn = np.cross(b - a, c - a)
        nn = nn / np.linalg.norm(nn)
        return nn, float(nn @ a)

    planes = [plane(f) for f in faces]
    for f, (nn, off) in zip(faces, planes):
        assert nn @ centroid - off < 0
    for i in range(n):
        if i in (i0, i1, i2, i3):
            continue
        p = P[i]
        visible = [k for k, (nn, off) in enumerate(planes) if nn @ p - off > eps]
        if not visible:
            continue
        vis = set(visible)
        edges: Dict[Tuple[int, int], int] = {}
        for k in visible:
            a, b, c = faces[k]
            for e in ((a, b), (b, c), (c, a)):
                edges[e] = edges.get(e, 0) + 1
        horizon = [e for e in edges if (e[1], e[0]) not in edges]
        faces = [f for k, f in enumerate(faces) if k not in vis]
        planes = [pl for k, pl in enumerate(planes) if k not in vis]
        for a, b in horizon:
            f = (a, b, i)
            faces.append(f)
            planes.append(plane(f))
    return np.array(faces, dtype=np.int64)


def _shape_meshes(s: dict, segments: int) -> List[Mesh]:
    """The meshes of one ``collision_shapes()`` entry, in its body frame."""
    label = f"{s['link']}:{s['origin']}"
    if s["kind"] == "capsule":
        return [capsule_mesh(s["a"], s["b"], float(s["radius"]), segments=segments, name=label)]
    T = np.asarray(s["placement"], dtype=float)
    prim = s.get("primitive")
    if s.get("vertices") is not None and s.get("triangles") is not None:
        m = Mesh(np.asarray(s["vertices"], dtype=float), np.asarray(s["triangles"], dtype=np.int64), label)
    elif prim is not None and prim.get("type") == "sphere":
        m = sphere_mesh(float(prim["radius"]), segments=segments, rings=max(4, segments // 2), name=label)
    elif prim is not None and prim.get("type") == "cylinder":
        m = cylinder_mesh(float(prim["radius"]), float(prim["length"]), axis=prim.get("axis", "y"), segments=segments, name=label)
    elif prim is not None and prim.get("type") == "capsule":
        m = capsule_mesh(prim["a"], prim["b"], float(prim["radius"]), segments=segments, name=label)
    else:
        return []
    return [m.transformed(T)]


def body_meshes(h, segments: int = 16) -> Dict[str, List[Mesh]]:
    """{body link: its collision shapes as meshes in the body frame} for every body of
    :func:`skeleton` (bodies without shapes map to an empty list)."""
    out: Dict[str, List[Mesh]] = {b: [] for b in skeleton(h).bodies}
    for s in h.collision_shapes():
        out.setdefault(s["body_frame"], []).extend(_shape_meshes(s, segments))
    return out


def shape_mesh(shape: str, p: Dict[str, Any], segments: int = 24) -> Optional[Mesh]:
    """An obstacle shape (``box``, ``sphere``, ``capsule``, ``cylinder``, ``mesh``) with its
    parameters as a mesh in its own frame; None for a shape this module does not know."""
    if shape == "box":
        return box_mesh(p["size"])
    if shape == "sphere":
        return sphere_mesh(float(p["radius"]), segments=segments, rings=segments // 2)
    if shape == "capsule":
        L = float(p["length"])
        return capsule_mesh([0, 0, -L / 2], [0, 0, L / 2], float(p["radius"]), segments=segments)
    if shape == "cylinder":
        return cylinder_mesh(float(p["radius"]), float(p["length"]), axis="z", segments=segments)
    if shape == "mesh":
        v = np.asarray(p["vertices"], dtype=float)
        return Mesh(v, convex_hull(v))
    return None


def obstacle_meshes(scene, segments: int = 24) -> List[Mesh]:
    """The scene's obstacles as meshes in the world frame, one per obstacle, named after it."""
    out: List[Mesh] = []
    for o in scene.obstacles:
        m = shape_mesh(o.shape, o.params, segments)
        if m is not None:
            out.append(Mesh(m.transformed(np.asarray(o.pose, dtype=float)).vertices, m.faces, o.name))
    return out


def held_mesh(scene, segments: int = 24) -> Optional[Tuple[str, Mesh]]:
    """A relocation's held object: the palm frame that holds it and its mesh in that frame
    (placed at the grip), or None when the scene's task holds nothing."""
    r = getattr(scene, "relocation", None)
    if r is None or r["object"] is None:
        return None
    o = dict(r["object"])
    m = shape_mesh(o["shape"], o, segments)
    if m is None:
        return None
    frame = "right_hand" if r["hand"] == "right" else "left_hand"
    return frame, Mesh(m.transformed(np.asarray(o["pose"], dtype=float)).vertices, m.faces, o["name"])
