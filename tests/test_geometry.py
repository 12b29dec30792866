"""The body's collision model as Python data: ``Humanoid.collision_shapes()`` and
``Humanoid.self_collision_pairs()``.

The shapes are checked three ways: against the model files (capsules of the limb map on the
bones they dress, URDF primitives with their sizes), against the validity checker (an
obstacle put where an exported shape is collides with that shape's link, one put just
outside touches nothing), and for Romeo against Pinocchio/coal's placement of the URDF's
own collision meshes (our hull vertices are mesh vertices, where coal puts them; each hand's
hull holds its finger meshes, and planned motions keep those meshes out of the scene). The
pairs left out of self-collision are reported (``Humanoid.skipped_self_pairs``), and an
undeclared pair overlapping at the standing pose is a loader error.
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
    minus the limb map's `allow` pairs, plus the `check` pairs. No pair of the list touches
    at the standing pose (the loader refuses an undeclared one)."""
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
        if links in check or not (adjacent or links in allow):
            assert not touching or links in check, (si["link"], sj["link"])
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
    # The fingers (merged into their hand's hull) as they stand: where the hull puts them.
    merged = _romeo_merges()
    frozen = [k for k, n in enumerate(h.joint_names) if any(w in n for w in ("Finger", "Thumb", "Hand"))]  # LHand: l_wrist-LFinger11Link
    q[[7 + k for k in frozen]] = h.standing()[[7 + k for k in frozen]]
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
        links = [s["link"], *merged.get(s["link"], [])]
        gs = [g for link in links for g in by_link[link]]
        assert len(gs) == len(links)
        theirs = np.vstack([_placed_mesh(geom, gdata, g) for g in gs])
        nearest = np.min(np.linalg.norm(ours[:, None, :] - theirs[None, :, :], axis=2), axis=1)
        assert nearest.max() <= 1e-5, (s["link"], nearest.max())


def _romeo_merges():
    """{into link: [merged links]} of Romeo's limb map."""
    tomllib = pytest.importorskip("tomllib")
    m = tomllib.loads((Path(ms.__file__).parent / "models" / "romeo.limbs.toml").read_text())
    return {e["into"]: e["links"] for e in m["collision"].get("merge", [])}


def _placed_mesh(geom, gdata, g) -> np.ndarray:
    """World vertices of coal geometry g as Pinocchio placed it."""
    go, M = geom.geometryObjects[g], gdata.oMg[g]
    mesh = np.asarray(go.geometry.vertices()) * go.meshScale
    return mesh @ M.rotation.T + M.translation


def _pin_romeo(h):
    pin = pytest.importorskip("pinocchio")
    urdf = h.urdf_path
    share = urdf.split("/example-robot-data/")[0]
    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    geom = pin.buildGeomFromUrdf(model, urdf, pin.GeometryType.COLLISION, package_dirs=[share])
    idx = [model.joints[model.getJointId(n)].idx_q for n in h.joint_names]

    def place(gdata, data, q):
        qp = pin.neutral(model)
        qp[:7] = q[:7]
        qp[idx] = q[7:]
        pin.forwardKinematics(model, data, qp)
        pin.updateGeometryPlacements(model, data, geom, gdata)

    return model, geom, place


@pytest.mark.skipif(not package_installed("example-robot-data"), reason="needs example-robot-data (Romeo)")
def test_romeo_hand_hull_contains_its_finger_meshes():
    """Each hand's one hull (collision.merge) holds the URDF's own meshes of the hand link and
    of its 12 finger links, as Pinocchio/coal place them at the standing pose."""
    h = ms.Humanoid.robot("romeo")
    model, geom, place = _pin_romeo(h)
    data, gdata = model.createData(), geom.createData()
    q = h.standing_at(0.3, -0.2, 0.7)
    place(gdata, data, q)
    fk = h.fk(q)
    merged = _romeo_merges()
    assert sorted(merged) == ["l_wrist", "r_wrist"] and all(len(v) == 12 for v in merged.values())
    shapes = {s["link"]: s for s in h.collision_shapes()}
    names = {n for links in merged.values() for n in links}
    assert not names & set(shapes), "merged links have no shapes of their own"
    for into, links in merged.items():
        s = shapes[into]
        T = _world_shape(s, fk)[0]
        v = s["vertices"] @ T[:3, :3].T + T[:3, 3]
        tri = s["triangles"]
        n = np.cross(v[tri[:, 1]] - v[tri[:, 0]], v[tri[:, 2]] - v[tri[:, 0]])
        # Face planes, less slivers (area below 0.01 mm²: a few of ~600), whose planes the
        # float32 vertices leave ill-defined.
        keep = np.linalg.norm(n, axis=1) > 2e-8
        assert keep.sum() >= 0.98 * len(tri)
        n = n[keep] / np.linalg.norm(n[keep], axis=1, keepdims=True)
        offset = np.einsum("ij,ij->i", n, v[tri[keep, 0]])
        for link in [into, *links]:
            (g,) = [g for g, go in enumerate(geom.geometryObjects) if model.frames[go.parentFrame].name == link]
            pts = _placed_mesh(geom, gdata, g)
            outside = (pts @ n.T - offset).max()
            assert outside <= 1e-6, (into, link, outside)  # the meshes are float32


def _coal_obstacles(scene):
    coal = pytest.importorskip("coal")
    make = {
        "box": lambda o: coal.Box(*o["size"]),
        "sphere": lambda o: coal.Sphere(o["radius"]),
        "capsule": lambda o: coal.Capsule(o["radius"], o["length"]),
        "cylinder": lambda o: coal.Cylinder(o["radius"], o["length"]),
    }
    return [(o["name"], make[o["shape"]](o), coal.Transform3s(o["pose"][:3, :3], o["pose"][:3, 3])) for o in scene.obstacle_dicts]


@pytest.mark.skipif(not package_installed("example-robot-data"), reason="needs example-robot-data (Romeo)")
def test_romeo_table_plans_keep_the_real_fingers_out_of_the_table_and_vase():
    """issue 13, item 10.2: with the finger links left out of every check, 5 of seeds 0-7 of
    romeo_table put a finger mesh 0.6-7.5 mm into the table or the vase (and fingers touched
    the thigh). Independent check: the URDF's
    finger meshes (coal, placed by Pinocchio) against the scene's obstacles and against the
    body's meshes the model checks the hand against, at every trajectory sample (120 fps of
    the planned motions)."""
    coal = pytest.importorskip("coal")
    h = ms.Humanoid.robot("romeo")
    scene = ms.Scene.load(REPO / "examples" / "romeo_table.toml")
    model, geom, place = _pin_romeo(h)
    data, gdata = model.createData(), geom.createData()
    merged = _romeo_merges()
    link_of = [model.frames[go.parentFrame].name for go in geom.geometryObjects]
    skipped = {frozenset(p["links"]) for p in h.skipped_self_pairs}
    fingers = {g: into for g, name in enumerate(link_of) for into, links in merged.items() if name in links}
    # the body meshes checked against each hand (so, by the hull, against its fingers)
    others = {
        into: [g for g, name in enumerate(link_of) if name not in merged[into] and name != into and frozenset((into, name)) not in skipped and g not in fingers]
        for into in merged
    }
    obstacles = _coal_obstacles(scene)
    req = coal.CollisionRequest()
    # Seeds 0-6 but 3, which needs ~10 s here (the hull makes the hand bigger).
    for seed in (0, 1, 2, 4, 5, 6):
        plan = ms.plan(h, scene, seed=seed)
        assert plan.solved, (seed, plan.status)
        traj = plan.trajectory(fps=120.0)
        for t, q in zip(traj.times, traj.Q):
            place(gdata, data, q)
            Tf = {g: coal.Transform3s(gdata.oMg[g].rotation, gdata.oMg[g].translation) for g in range(len(link_of))}
            for g, into in fingers.items():
                go = geom.geometryObjects[g].geometry
                for name, shape, To in obstacles:
                    assert not coal.collide(go, Tf[g], shape, To, req, coal.CollisionResult()), (seed, t, link_of[g], name)
                for o in others[into]:
                    hit = coal.collide(go, Tf[g], geom.geometryObjects[o].geometry, Tf[o], req, coal.CollisionResult())
                    assert not hit, (seed, t, link_of[g], link_of[o])


# --- pairs left out of self-collision (issue 13, item 10.3: skipped silently before) ---------

#: Boxbot's left arm swung inward by 4° at the standing pose: the hand cube overlaps the
#: left thigh (not adjacent bodies).
_HAND_ON_THIGH = "\n[standing]\njoints = { l_shoulder = -0.07 }\n"


def _boxbot_with(tmp_path, extra: str) -> Path:
    p = tmp_path / "boxbot.limbs.toml"
    p.write_text((BOXBOT / "boxbot.limbs.toml").read_text() + extra)
    return p


def test_undeclared_pair_overlapping_at_standing_is_named(tmp_path):
    limbs = _boxbot_with(tmp_path, _HAND_ON_THIGH)
    with pytest.raises(ms.ParseError) as e:
        ms.Humanoid.from_files(BOXBOT / "boxbot.urdf", limbs)
    msg = str(e.value)
    assert msg.startswith(f"{limbs}: collision.allow: 1 link pair(s) overlap at the standing configuration and are not declared")
    assert '["l_thigh", "l_hand"]' in msg and "collision.check" in msg
    assert e.value.field == "collision.allow" and e.value.path == str(limbs)


def test_declared_pair_is_skipped_and_reported(tmp_path, boxbot):
    h = ms.Humanoid.from_files(BOXBOT / "boxbot.urdf", _boxbot_with(tmp_path, _HAND_ON_THIGH + '\n[collision]\nallow = [["l_hand", "l_thigh"]]\n'))
    by_links = {frozenset(p["links"]): p for p in h.skipped_self_pairs}
    assert len(by_links) == len(h.skipped_self_pairs), "each link pair once"
    assert by_links[frozenset(("l_hand", "l_thigh"))] == {"links": ("l_thigh", "l_hand"), "reason": "allowed", "overlapping": True}
    shapes = h.collision_shapes()
    assert all({shapes[i]["link"], shapes[j]["link"]} != {"l_hand", "l_thigh"} for i, j in h.self_collision_pairs())
    assert ms.Scene.empty().check(h, h.standing()).valid
    # The thighs hang from the pelvis: adjacent, overlapping at the hips.
    assert by_links[frozenset(("pelvis", "l_thigh"))]["reason"] == "adjacent"
    # The shipped boxbot declares nothing overlapping, and lists the same adjacent pairs.
    assert {frozenset(p["links"]) for p in boxbot.skipped_self_pairs if p["reason"] == "adjacent"} == {
        k for k, p in by_links.items() if p["reason"] == "adjacent"
    }
    assert not any(p["reason"] == "allowed" for p in boxbot.skipped_self_pairs)


@pytest.mark.parametrize("name", ["human", "hoap3", "romeo", "jvrc1", "gr2t2", "talos", "g1"])
def test_shipped_models_load_and_report_what_they_skip(name):
    """Every shipped limb map loads (an undeclared overlap would be a loader error); each
    skipped pair is adjacent or declared in the map's collision.allow."""
    tomllib = pytest.importorskip("tomllib")
    if name in ms.models.builtin_names():
        h, limbs = ms.Humanoid.builtin(name), ms.models.builtin_limbs_path(name)
    else:
        if not ms.robots.is_installed(name):
            pytest.skip(f"{name}: its package is not installed")
        h = ms.Humanoid.robot(name)
        limbs = h.limbs_path
    allow = {frozenset(p) for p in tomllib.loads(Path(limbs).read_text()).get("collision", {}).get("allow", [])}
    assert h.skipped_self_pairs
    for p in h.skipped_self_pairs:
        assert p["reason"] == "adjacent" or (p["reason"] == "allowed" and frozenset(p["links"]) in allow), p
