"""The body's collision model as Python data: ``Humanoid.collision_shapes()`` and
``Humanoid.self_collision_pairs()``.

The shapes are checked three ways: against the model files (capsules of the limb map on the
bones they dress, URDF primitives with their sizes), against the validity checker (an
obstacle put where an exported shape is collides with that shape's link, one put just
outside touches nothing), and for Romeo against Pinocchio/coal's placement of the URDF's
own collision meshes (our hull vertices are mesh vertices, where coal puts them).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import multiskill as ms
from multiskill import _native

from conftest import REPO, package_installed, random_configs

BOXBOT = REPO / "crates" / "multiskill" / "tests" / "data"


@pytest.fixture(scope="module")
def boxbot() -> ms.Humanoid:
    return ms.Humanoid.from_files(BOXBOT / "boxbot.urdf", BOXBOT / "boxbot.limbs.toml")


def _models(human, hoap3, boxbot):
    return {"human": human, "hoap3": hoap3, "boxbot": boxbot}


# --- geometry helpers (world frame) ----------------------------------------------------------


def _apply(T: np.ndarray, p: np.ndarray) -> np.ndarray:
    return T[:3, :3] @ p + T[:3, 3]


def _point_segment_distance(p, a, b) -> float:
    d = b - a
    t = 0.0 if d @ d < 1e-24 else float(np.clip((p - a) @ d / (d @ d), 0.0, 1.0))
    return float(np.linalg.norm(a + t * d - p))


def _segment_distance(p1, q1, p2, q2) -> float:
    """Distance between two segments, by dense sampling refined with the point distance
    (plenty for the tolerances here, and independent of the core's closed form)."""
    ts = np.linspace(0.0, 1.0, 201)
    d = min(_point_segment_distance(p1 + t * (q1 - p1), p2, q2) for t in ts)
    return min(d, min(_point_segment_distance(p2 + t * (q2 - p2), p1, q1) for t in ts))


def _world_shape(shape, fk):
    """(T_world_shape, world segment or None) of an exported shape."""
    T_wb = fk[shape["body_frame"]]
    if shape["kind"] == "capsule":
        return T_wb, (_apply(T_wb, shape["a"]), _apply(T_wb, shape["b"]))
    return T_wb @ shape["placement"], None


def _may_touch_ball(shape, fk, c: np.ndarray, r: float) -> bool:
    """Whether a ball (centre c, radius r) may touch the shape: exact for capsules, spheres
    and cylinders; for polyhedra, c within r of every face plane (a superset of touching)."""
    T, seg = _world_shape(shape, fk)
    if seg is not None:
        return _point_segment_distance(c, *seg) <= shape["radius"] + r
    local = T[:3, :3].T @ (c - T[:3, 3])
    prim = shape["primitive"]
    if prim is not None and prim["type"] == "sphere":
        return float(np.linalg.norm(local)) <= prim["radius"] + r
    if prim is not None and prim["type"] == "cylinder":
        radial = float(np.hypot(local[0], local[2]))
        return abs(local[1]) <= 0.5 * prim["length"] + r and radial <= prim["radius"] + r
    if prim is not None and prim["type"] == "capsule":
        return _point_segment_distance(local, prim["a"], prim["b"]) <= prim["radius"] + r
    v, tri = shape["vertices"], shape["triangles"]
    n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
    keep = np.linalg.norm(n, axis=1) > 1e-15
    n = n[keep] / np.linalg.norm(n[keep], axis=1, keepdims=True)
    return bool(np.all(np.einsum("ij,ij->i", n, local - v[tri[keep, 0]]) <= r + 1e-12))


def _interior_point(shape, fk) -> np.ndarray:
    """A world point well inside the shape."""
    T, seg = _world_shape(shape, fk)
    if seg is not None:
        return 0.5 * (seg[0] + seg[1])
    prim = shape["primitive"]
    if prim is not None and prim["type"] == "capsule":
        return _apply(T, 0.5 * (prim["a"] + prim["b"]))
    if shape["vertices"] is not None:
        return _apply(T, shape["vertices"].mean(axis=0))
    return T[:3, 3]


def _sphere_scene(c, r: float) -> ms.Scene:
    x, y, z = (float(v) for v in c)
    return ms.Scene.parse(f'[[obstacle]]\nname = "probe"\nshape = "sphere"\nradius = {r}\nposition = [{x!r}, {y!r}, {z!r}]\n')


# --- the dicts -------------------------------------------------------------------------------


def test_build_profile_is_named():
    assert _native._build_profile() in ("debug", "release")


@pytest.mark.parametrize("name", ["human", "hoap3", "boxbot"])
def test_shape_dicts_are_well_formed(name, human, hoap3, boxbot):
    h = _models(human, hoap3, boxbot)[name]
    shapes = h.collision_shapes()
    assert shapes, name
    frames = set(h.frame_names)
    for i, s in enumerate(shapes):
        assert s["index"] == i
        assert s["link"] in frames and s["body_frame"] in frames
        assert s["kind"] in ("capsule", "convex")
        P = s["placement"]
        assert P.shape == (4, 4)
        assert np.allclose(P[:3, :3].T @ P[:3, :3], np.eye(3), atol=1e-12)
        assert np.allclose(P[3], [0, 0, 0, 1])
        assert s["bound_radius"] > 0 and s["bound_center"].shape == (3,)
        if s["kind"] == "capsule":
            assert np.array_equal(P, np.eye(4)), "capsule end points are already in the body frame"
            assert s["a"].shape == (3,) and s["b"].shape == (3,) and s["radius"] > 0
            # the bounding sphere holds the capsule
            for p in (s["a"], s["b"]):
                assert np.linalg.norm(p - s["bound_center"]) + s["radius"] <= s["bound_radius"] + 1e-12
        else:
            if s["vertices"] is not None:
                v = s["vertices"]
                assert v.ndim == 2 and v.shape[1] == 3 and len(v) >= 4
                assert s["triangles"].shape[1] == 3 and s["triangles"].max() < len(v)
                world_body = v @ P[:3, :3].T + P[:3, 3]
                assert np.all(np.linalg.norm(world_body - s["bound_center"], axis=1) <= s["bound_radius"] + 1e-9)
            else:
                assert s["primitive"]["type"] in ("sphere", "cylinder", "capsule")


def test_boxbot_primitives_match_its_urdf(boxbot):
    shapes = {s["link"]: s for s in boxbot.collision_shapes()}
    pelvis = shapes["pelvis"]
    assert pelvis["primitive"]["type"] == "box"
    assert np.allclose(pelvis["primitive"]["half_extents"], [0.1, 0.15, 0.05])
    assert np.allclose(np.ptp(pelvis["vertices"], axis=0), [0.2, 0.3, 0.1])
    thigh = shapes["l_thigh"]
    assert thigh["primitive"] == {"type": "cylinder", "radius": 0.04, "length": 0.4, "axis": "y"}
    # parry's cylinder axis (shape y) is the URDF cylinder's axis (link z), centred 0.2 below
    P = thigh["placement"]
    assert np.allclose(P[:3, :3] @ [0, 1, 0], [0, 0, 1]) or np.allclose(P[:3, :3] @ [0, 1, 0], [0, 0, -1])
    assert np.allclose(P[:3, 3], [0, 0, -0.2])
    # l_hand is fixed to l_arm: its coordinates are in the l_arm body frame, 0.33 below
    hand = shapes["l_hand"]
    assert hand["body_frame"] == "l_arm" and hand["primitive"] is None
    assert np.allclose(hand["placement"][:3, 3], [0, 0, -0.33])
    assert np.allclose(hand["vertices"].min(axis=0), [-0.05] * 3) and np.allclose(hand["vertices"].max(axis=0), [0.05] * 3)
    assert shapes["r_hand"]["primitive"] == {"type": "sphere", "radius": 0.03}
    assert shapes["r_hand"]["body_frame"] == "r_arm"


def test_capsules_ride_on_their_bones(human):
    """The forearm capsule lies on the elbow–wrist line, 0.02 and 0.235 m from the elbow
    (human.limbs.toml), whatever the configuration."""
    shapes = [s for s in human.collision_shapes() if s["link"] == "l_forearm"]
    assert len(shapes) == 1 and shapes[0]["body_frame"] == "l_forearm"
    s = shapes[0]
    for q in random_configs(human, 25, seed=3):
        fk = human.fk(q)
        elbow = fk["l_forearm"][:3, 3]
        wrist = fk["l_forearm_twist_link"][:3, 3]
        axis = (wrist - elbow) / np.linalg.norm(wrist - elbow)
        a, b = _apply(fk[s["body_frame"]], s["a"]), _apply(fk[s["body_frame"]], s["b"])
        for p, along in ((a, 0.02), (b, 0.235)):
            assert np.linalg.norm(p - (elbow + along * axis)) <= 1e-9


@pytest.mark.parametrize("name", ["human", "boxbot"])
def test_exported_shapes_are_where_the_checker_sees_them(name, human, hoap3, boxbot):
    """A 5 mm ball inside an exported shape collides with that shape's link (or with another
    shape that the exported geometry says it touches); the same ball just outside the shape,
    touching no exported shape, is clear."""
    h = _models(human, hoap3, boxbot)[name]
    shapes = h.collision_shapes()
    q = h.standing()
    fk = h.fk(q)
    assert ms.Scene.empty().check(h, q), "the standing pose is valid"
    r = 0.005
    rng = np.random.default_rng(5)
    for s in shapes:
        c = _interior_point(s, fk)
        res = _sphere_scene(c, r).check(h, q)
        assert not res and res.kind == "obstacle_collision", (s["link"], res.reason)
        touching = {t["link"] for t in shapes if _may_touch_ball(t, fk, c, r)}
        assert s["link"] in touching
        assert res.details["link"] in touching, (s["link"], res.details)
        # just outside: 1 cm off the surface, in a random direction away from the shape
        if s["kind"] == "capsule":
            a, b = _world_shape(s, fk)[1]
            d = np.cross(b - a, rng.normal(size=3))
            d /= np.linalg.norm(d)
            out = c + d * (s["radius"] + r + 0.01)
            if any(_may_touch_ball(t, fk, out, r) for t in shapes):
                continue
            assert _sphere_scene(out, r).check(h, q), (s["link"], "ball outside the capsule")


# --- the pair list ---------------------------------------------------------------------------


@pytest.mark.parametrize("name", ["human", "hoap3", "boxbot"])
def test_pairs_index_shapes_on_different_links(name, human, hoap3, boxbot):
    h = _models(human, hoap3, boxbot)[name]
    shapes = h.collision_shapes()
    pairs = h.self_collision_pairs()
    assert pairs and len(set(pairs)) == len(pairs)
    for i, j in pairs:
        assert 0 <= i < j < len(shapes)
        assert shapes[i]["link"] != shapes[j]["link"]
        assert shapes[i]["body_frame"] != shapes[j]["body_frame"], "no pair within one rigid body"


def test_human_pair_list_follows_its_rules(human):
    """The human's 200 pairs (the count `cargo bench -p multiskill --bench kinematics --
    human` prints as self_pairs), rebuilt here from the rules: shapes on different bodies,
    minus bodies adjacent in the tree of bodies that carry geometry (tree from Pinocchio),
    minus the limb map's `allow` pairs and pairs touching at the standing pose, plus the
    `check` pairs."""
    pin = pytest.importorskip("pinocchio")
    tomllib = pytest.importorskip("tomllib")
    limbs = tomllib.loads(ms.models.builtin_limbs_path("human").read_text())["collision"]
    allow = {frozenset(p) for p in limbs.get("allow", [])}
    check = {frozenset(p) for p in limbs.get("check", [])}
    model = pin.buildModelFromUrdf(str(ms.models.builtin_urdf_path("human")), pin.JointModelFreeFlyer())

    shapes = human.collision_shapes()
    joint_of = {s["body_frame"]: model.frames[model.getFrameId(s["body_frame"])].parentJoint for s in shapes}
    with_geometry = set(joint_of.values())

    def geometric_parent(j):
        j = model.parents[j]
        while j > 0 and j not in with_geometry:
            j = model.parents[j]
        return j if j in with_geometry else None

    fk = human.fk(human.standing())
    seg = [_world_shape(s, fk)[1] for s in shapes]
    expected = set()
    for i, j in itertools.combinations(range(len(shapes)), 2):
        si, sj = shapes[i], shapes[j]
        ji, jj = joint_of[si["body_frame"]], joint_of[sj["body_frame"]]
        if ji == jj:
            continue
        links = frozenset((si["link"], sj["link"]))
        adjacent = geometric_parent(ji) == jj or geometric_parent(jj) == ji
        touching = _segment_distance(*seg[i], *seg[j]) <= si["radius"] + sj["radius"]
        if links in check or not (adjacent or links in allow or touching):
            expected.add((i, j))
    assert set(human.self_collision_pairs()) == expected
    assert len(expected) == 200


# --- Romeo: our hulls against the URDF meshes as Pinocchio/coal place them -------------------


@pytest.mark.skipif(not package_installed("example-robot-data"), reason="needs example-robot-data (Romeo)")
def test_romeo_hull_vertices_are_urdf_mesh_vertices():
    pin = pytest.importorskip("pinocchio")
    h = ms.Humanoid.robot("romeo")
    urdf = h.urdf_path
    share = urdf.split("/example-robot-data/")[0]
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION, package_dirs=[share])
    data, gdata = model.createData(), geom.createData()
    q = random_configs(h, 1, seed=2, spread=0.3)[0]
    qp = pin.neutral(model)
    qp[:7] = q[:7]
    for k, name in enumerate(h.joint_names):
        qp[model.joints[model.getJointId(name)].idx_q] = q[7 + k]
    pin.forwardKinematics(model, data, qp)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    fk = h.fk(q)
    by_link = {}
    for g, go in enumerate(geom.geometryObjects):
        by_link.setdefault(model.frames[go.parentFrame].name, []).append(g)
    shapes = h.collision_shapes()
    assert all(s["kind"] == "convex" and s["primitive"] is None for s in shapes)
    for s in shapes:
        T = _world_shape(s, fk)[0]
        ours = s["vertices"] @ T[:3, :3].T + T[:3, 3]
        (g,) = by_link[s["link"]]
        M = gdata.oMg[g]
        mesh = np.asarray(geom.geometryObjects[g].geometry.vertices()) * geom.geometryObjects[g].meshScale
        theirs = mesh @ M.rotation.T + M.translation
        nearest = np.min(np.linalg.norm(ours[:, None, :] - theirs[None, :, :], axis=2), axis=1)
        assert nearest.max() <= 1e-5, (s["link"], nearest.max())
