"""MJCF (MuJoCo's model format) generated from our humanoid model, not from MuJoCo's URDF
import.

What is taken from the core (``Humanoid.bodies()``, ``collision_shapes()``, ``limb_info``):

- the merged tree: one MuJoCo body per moving body (fixed links merged, as the planner sees
  them), placed at its joint's origin, with the joint's axis and range;
- each body's mass, COM and inertia as the core merged them over its fixed links (the
  parallel-axis sum, as Pinocchio does);
- the collision shapes the planner checks: the limb map's capsules, the URDF's primitives,
  and the convex hulls the core made of the URDF's meshes (STL and COLLADA alike);
- a thin contact box under each sole, of the limb map's sole size, on the foot frame: the
  support rectangle the planner's balance check uses is what touches the floor.

MuJoCo's own URDF import would lose or change: ``.dae`` meshes (it cannot read COLLADA:
Romeo's and JVRC-1's collision geometry would be missing), ``package://`` paths (they must
be made absolute first), the fixed-link merging with its summed inertias (it fuses fixed
links only with ``fusestatic`` and then without our limb map's hull merges), the limb map's
capsules (the built-in models' collision shapes), the sole rectangles, and any actuator:
URDF has no position servos, so the import would give a model that cannot stand.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Tuple

import numpy as np

__all__ = ["MjcfModel", "build_mjcf", "FLOOR_FRICTION", "GRAVITY", "TIMESTEP"]

#: Sliding friction coefficient of the floor against a sole: dry rubber on a hard floor is
#: 0.8-1.0; the lower end, so that the check errs on the safe side. The quasi-static check's
#: friction cones use the same value.
FLOOR_FRICTION = 0.8
#: m/s² (MuJoCo's default; the core's balance check is geometric and needs none).
GRAVITY = 9.81
#: The simulation step: 1 kHz, the rate the position targets are given at.
TIMESTEP = 1e-3
#: Contact bits: the floor collides with the soles and the body, obstacles with the whole
#: body (feet included); the body never with itself (the plan is certified free of
#: self-collision, and neighbouring shapes overlap at the joints by construction).
_FLOOR_BIT, _OBSTACLE_BIT = 1, 2
#: MuJoCo refuses a moving body without mass (the core's massless links: the intermediate
#: bodies of ball joints, fingers without an <inertial>): they get this much (kg), with the
#: inertia of it at 10 cm (both above MuJoCo's mjMINVAL, 1e-15). Masses and COMs still agree
#: with ours to far below 1e-9 (Romeo's 25 such bodies add 2.5e-11 kg).
MASSLESS_MASS = 1e-12
#: Contact softness: a time constant of two steps (the shortest MuJoCo's documentation says
#: a step resolves) and an impedance near 1. MuJoCo's soft default (20 ms, 0.9-0.95) lets a
#: sole loaded near its edge sink there by millimetres and tip: the human leaning over one
#: foot with its COM 2 cm inside the sole tilted 4° and stayed so; with these, 0.03°.
CONTACT_SOLREF = f"{2 * TIMESTEP!r} 1"
CONTACT_SOLIMP = "0.99 0.999 0.001"
#: The servo loop's highest natural frequency, in radians per step (ω dt): the explicit
#: position feedback is stable below 2 (the damping is integrated implicitly).
SERVO_RATE = 0.5


@dataclass
class MjcfModel:
    """The generated MJCF text and what the simulation needs to map our q onto MuJoCo's."""

    xml: str
    #: MuJoCo body names, in our body order (body i > 0 moved by joint i - 1).
    body_names: List[str]
    joint_names: List[str]
    #: Per joint: position gain (N m / rad or N / m) and damping (N m s / rad).
    kp: np.ndarray
    kv: np.ndarray
    #: The load each gain was derived from: the gravity torque (N m) its joint may carry.
    load_torque: np.ndarray
    #: Foot frame name → (MuJoCo sole geom name, sole half size (2,)).
    soles: Dict[str, Tuple[str, np.ndarray]]
    friction: float
    #: Bodies whose merged inertia broke the triangle inequality MuJoCo requires (a rounded
    #: URDF's) and was raised minimally along its principal axes; masses and COMs untouched.
    balanced_inertias: List[str] = field(default_factory=list)


def _fmt(v) -> str:
    return " ".join(repr(float(x)) for x in np.ravel(v))


def _quat_wxyz(R: np.ndarray) -> np.ndarray:
    """A rotation matrix as a unit quaternion (w, x, y, z), Shepperd's method."""
    t = np.trace(R)
    if t > 0:
        s = math.sqrt(t + 1.0) * 2
        q = [0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s]
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2]) * 2
        q = [(R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s]
    elif R[1, 1] > R[2, 2]:
        s = math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2]) * 2
        q = [(R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s]
    else:
        s = math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1]) * 2
        q = [(R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s]
    q = np.asarray(q)
    return q / np.linalg.norm(q)


def _pose_attrs(el: ET.Element, T: np.ndarray) -> None:
    el.set("pos", _fmt(T[:3, 3]))
    el.set("quat", _fmt(_quat_wxyz(T[:3, :3])))


def _balanced(inertia: np.ndarray) -> Tuple[np.ndarray, bool]:
    """The inertia, with its principal moments raised just enough to satisfy the triangle
    inequality (I1 + I2 ≥ I3) when they do not."""
    w, V = np.linalg.eigh(0.5 * (inertia + inertia.T))
    w = np.maximum(w, 0.0)
    gap = w[2] - w[0] - w[1]
    if gap <= 1e-12 * max(w[2], 1e-300):
        return inertia, False
    w = w + np.array([0.5, 0.5, 0.0]) * gap * (1 + 1e-9)
    return V @ np.diag(w) @ V.T, True


def _subtrees(bodies) -> List[List[int]]:
    """Per body, the indices of the bodies in its subtree (itself included)."""
    out = [[i] for i in range(len(bodies))]
    for i in range(len(bodies) - 1, 0, -1):  # depth-first order: children after parents
        p = bodies[i]["parent"]
        out[p].extend(out[i])
    return out


def joint_loads(h, bodies=None) -> Tuple[np.ndarray, np.ndarray]:
    """Per joint, the gravity torque (N m) it may have to hold, and the mass that torque comes
    from: the weight of the part of the body the joint carries times that part's COM
    distance from the joint (at the standing pose; the worst orientation). A joint carries
    its outboard subtree; a leg joint, when its foot supports, also the rest of the body above
    it, so the larger of the two."""
    bodies = h.bodies() if bodies is None else bodies
    poses = h.fk(h.standing())
    M = h.total_mass
    world_com = np.array([poses[b["name"]][:3, :3] @ b["com"] + poses[b["name"]][:3, 3] for b in bodies])
    masses = np.array([b["mass"] for b in bodies])
    leg_joints = set()
    for leg in ("left_leg", "right_leg"):
        leg_joints.update(j - 7 for j in h.limb_joints(leg))
    loads = np.zeros(len(bodies) - 1)
    side_mass = np.zeros(len(bodies) - 1)
    for i, sub in enumerate(_subtrees(bodies)):
        if i == 0:
            continue
        p = poses[bodies[i]["name"]][:3, 3]
        m_out = masses[sub].sum()
        if m_out > 0:
            c_out = (masses[sub, None] * world_com[sub]).sum(0) / m_out
            loads[i - 1], side_mass[i - 1] = GRAVITY * m_out * np.linalg.norm(c_out - p), m_out
        if (i - 1) in leg_joints and M - m_out > 0:
            rest = np.setdiff1d(np.arange(len(bodies)), sub)
            c_in = (masses[rest, None] * world_com[rest]).sum(0) / (M - m_out)
            inboard = GRAVITY * (M - m_out) * np.linalg.norm(c_in - p)
            if inboard > loads[i - 1]:
                loads[i - 1], side_mass[i - 1] = inboard, M - m_out
    return loads, side_mass


def _limb_length(h, limb: str, poses, bodies) -> float:
    """The limb's first joint to its end frame at the standing pose."""
    info = h.limb_info(limb)
    base = poses[bodies[info["q_indices"][0] - 7 + 1]["name"]][:3, 3]  # joint j moves body j + 1
    return float(np.linalg.norm(poses[info["end_frame"]][:3, 3] - base))


def _path_joints(bodies, a: int, b: int) -> int:
    """The number of joints between bodies a and b in the tree."""
    def chain(i):
        out = []
        while i is not None:
            out.append(i)
            i = bodies[i]["parent"]
        return out

    ca, cb = chain(a), chain(b)
    common = set(ca) & set(cb)
    return sum(1 for i in ca if i not in common) + sum(1 for i in cb if i not in common)


def servo_deflection(h, bodies=None) -> float:
    """δ, the angle a joint's worst-case gravity load may deflect it (rad): the task
    tolerance's default (DEFAULT_TOLERANCE) shared by every joint on the way from a sole to a
    hand, each at the lever of a leg and an arm, so that all of them deflecting together
    still move the hand by at most the tolerance. Actual loads are far below the worst case."""
    from .. import _native

    bodies = h.bodies() if bodies is None else bodies
    poses = h.fk(h.standing())

    def body_of(frame):
        return next(i for i, b in enumerate(bodies) if frame in b["frames"])

    lever = max(_limb_length(h, a, poses, bodies) for a in ("left_arm", "right_arm")) + max(
        _limb_length(h, l, poses, bodies) for l in ("left_leg", "right_leg")
    )
    n = max(
        _path_joints(bodies, body_of(h.limb_info(leg)["end_frame"]), body_of(h.limb_info(arm)["end_frame"]))
        for leg in ("left_leg", "right_leg")
        for arm in ("left_arm", "right_arm")
    )
    return _native.DEFAULT_TOLERANCE / (max(n, 1) * lever)


def gains(h, bodies=None) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Position and velocity gains from each joint's load: kp = load / δ
    (:func:`servo_deflection`), kv = 2 √(kp I) (critically damped), I the load side's
    inertia about the joint as a point mass m r² (r = load / (m g)). The loop's natural
    frequency √(kp / I) = √(g / (r δ)) then depends on sizes only, not on masses."""
    bodies = h.bodies() if bodies is None else bodies
    loads, side_mass = joint_loads(h, bodies)
    delta = servo_deflection(h, bodies)
    # A massless tip still needs a servo: the lightest real load's.
    real = loads > 0
    if np.any(real):
        k = int(np.argmin(np.where(real, loads, np.inf)))
        loads = np.where(real, loads, loads[k])
        side_mass = np.where(real, side_mass, side_mass[k])
    else:
        loads, side_mass = np.ones_like(loads), np.ones_like(loads)
    kp = loads / delta
    r = loads / (GRAVITY * side_mass)
    kv = 2.0 * np.sqrt(kp * side_mass * r * r)
    return kp, kv, loads


def build_mjcf(h, scene=None, *, friction: float = FLOOR_FRICTION, actuated: bool = True) -> MjcfModel:
    """The MJCF of humanoid ``h`` (and of ``scene``'s obstacles, if given) on a floor at z = 0.

    The root body has a free joint; every moving joint of ours is a hinge (slide for a
    prismatic one) with our limits; ``actuated``: a position servo per joint, gains from
    :func:`gains`. MuJoCo's body names are our body names (the URDF links), its joints ours.
    """
    bodies = h.bodies()
    names = [b["name"] for b in bodies]
    root = ET.Element("mujoco", model=f"multiskill_{h.name}")
    ET.SubElement(root, "compiler", angle="radian", inertiafromgeom="false", autolimits="true", boundmass="0", boundinertia="0")
    default = ET.SubElement(root, "default")
    ET.SubElement(default, "geom", solref=CONTACT_SOLREF, solimp=CONTACT_SOLIMP)
    ET.SubElement(
        root, "option", timestep=repr(TIMESTEP), gravity=f"0 0 {-GRAVITY!r}", integrator="implicitfast", cone="elliptic"
    )
    size = ET.SubElement(root, "size")
    size.set("memory", "64M")
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="1280", offheight="720")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", rgb1=".8 .8 .8", rgb2=".6 .6 .6", width="512", height="512")
    ET.SubElement(asset, "material", name="grid", texture="grid", texrepeat="8 8")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="0 0 4", dir="0 0 -1", directional="true")
    ET.SubElement(
        world, "geom", name="floor", type="plane", size="0 0 0.05", material="grid",
        friction=f"{friction!r} 0.005 0.0001", contype="0", conaffinity=str(_FLOOR_BIT),
    )
    if scene is not None:
        for k, ob in enumerate(scene.obstacle_dicts):
            _obstacle(world, asset, ob, k)

    # The feet: which body carries each foot frame, and the sole there.
    soles_by_body: Dict[int, List[Tuple[str, np.ndarray, np.ndarray]]] = {}
    for leg in ("left_leg", "right_leg"):
        info = h.limb_info(leg)
        frame = info["end_frame"]
        bi = next(i for i, b in enumerate(bodies) if frame in b["frames"])
        soles_by_body.setdefault(bi, []).append((frame, np.asarray(b_frames(bodies[bi], frame)), 0.5 * np.asarray(info["sole_size"])))
    shapes_by_body: Dict[str, List[dict]] = {}
    for s in h.collision_shapes():
        shapes_by_body.setdefault(s["body_frame"], []).append(s)

    balanced: List[str] = []
    soles: Dict[str, Tuple[str, np.ndarray]] = {}
    elements: List[ET.Element] = []
    for i, b in enumerate(bodies):
        parent_el = world if i == 0 else elements[b["parent"]]
        el = ET.SubElement(parent_el, "body", name=b["name"])
        elements.append(el)
        if i == 0:
            ET.SubElement(el, "freejoint", name="root")
        else:
            j = b["joint"]
            _pose_attrs(el, np.asarray(j["origin"]))
            jel = ET.SubElement(
                el, "joint", name=j["name"], type="hinge" if j["kind"] == "revolute" else "slide", axis=_fmt(j["axis"]),
            )
            if math.isfinite(j["lower"]) and math.isfinite(j["upper"]):
                jel.set("range", _fmt([j["lower"], j["upper"]]))
        if b["mass"] > 0:
            inertia, fixed = _balanced(np.asarray(b["inertia"]))
            if fixed:
                balanced.append(b["name"])
            I = inertia
            ET.SubElement(
                el, "inertial", pos=_fmt(b["com"]), mass=repr(float(b["mass"])),
                fullinertia=_fmt([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]),
            )
        elif i > 0:
            tiny = MASSLESS_MASS * 0.1**2
            ET.SubElement(el, "inertial", pos="0 0 0", mass=repr(MASSLESS_MASS), diaginertia=_fmt([tiny, tiny, tiny]))
        foot_body = i in soles_by_body
        contype = _OBSTACLE_BIT if foot_body else (_FLOOR_BIT | _OBSTACLE_BIT)
        for s in shapes_by_body.get(b["name"], []):
            _shape(el, asset, s, contype)
        for frame, T, half in soles_by_body.get(i, []):
            # The sole: a thin box whose bottom face is the sole rectangle (the foot frame lies
            # on the sole, z up); only that face ever touches the floor.
            thickness = 0.05 * float(half.min())
            T_box = T @ _translation([0.0, 0.0, thickness])
            gname = f"{frame}_sole"
            g = ET.SubElement(
                el, "geom", name=gname, type="box", size=_fmt([half[0], half[1], thickness]),
                contype=str(_FLOOR_BIT), conaffinity="0", friction=f"{friction!r} 0.005 0.0001", rgba="0.2 0.2 0.2 1",
            )
            _pose_attrs(g, T_box)
            soles[frame] = (gname, half)

    kp = kv = loads = np.zeros(len(bodies) - 1)
    if actuated:
        kp, kv, loads = gains(h, bodies)
        act = ET.SubElement(root, "actuator")
        # Per joint a PD servo in two halves: a position actuator (kp, target q) and a velocity
        # actuator (kv, target q̇), so that the damping acts on the velocity error (a servo
        # fed the trajectory's rates) rather than on the velocity itself, which would make
        # the joint lag by kv q̇ / kp. Actuators 0..n-1 are the positions, n..2n-1 the rates.
        for k, b in enumerate(bodies[1:]):
            j = b["joint"]
            a = ET.SubElement(act, "position", name=j["name"], joint=j["name"], kp=repr(float(kp[k])))
            if math.isfinite(j["lower"]) and math.isfinite(j["upper"]):
                a.set("ctrlrange", _fmt([j["lower"], j["upper"]]))
            # A servo's rotor inertia (armature), sized so that the step resolves its loop
            # whatever the links' inertia: √(kp / armature) = SERVO_RATE / dt. (The load's own
            # inertia, where the body is a closed chain on two feet, is no bound to rely on.)
            elements[k + 1].find("joint").set("armature", repr(float(kp[k]) * (TIMESTEP / SERVO_RATE) ** 2))
        for k, b in enumerate(bodies[1:]):
            j = b["joint"]
            ET.SubElement(act, "velocity", name=j["name"] + "_rate", joint=j["name"], kv=repr(float(kv[k])))
    ET.indent(root)
    return MjcfModel(
        xml=ET.tostring(root, encoding="unicode"),
        body_names=names,
        joint_names=list(h.joint_names),
        kp=np.asarray(kp),
        kv=np.asarray(kv),
        load_torque=np.asarray(loads),
        soles=soles,
        friction=friction,
        balanced_inertias=balanced,
    )


def b_frames(body: dict, frame: str) -> np.ndarray:
    return np.asarray(body["frames"][frame], dtype=float)


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


_Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])  # x → x, y → z


def _shape(body_el: ET.Element, asset: ET.Element, s: dict, contype: int) -> None:
    """One collision shape of ours as a MuJoCo geom in its body."""
    common = dict(contype=str(contype), conaffinity="0", rgba="0.7 0.7 0.75 1", name=f"shape{s['index']}")
    if s["kind"] == "capsule":
        ET.SubElement(body_el, "geom", type="capsule", fromto=_fmt(np.r_[s["a"], s["b"]]), size=repr(float(s["radius"])), **common)
        return
    T = np.asarray(s["placement"], dtype=float)
    prim = s.get("primitive")
    if prim is None:
        mname = f"hull{s['index']}"
        ET.SubElement(asset, "mesh", name=mname, vertex=_fmt(s["vertices"]))
        g = ET.SubElement(body_el, "geom", type="mesh", mesh=mname, **common)
        _pose_attrs(g, T)
        return
    kind = prim["type"]
    if kind == "box":
        g = ET.SubElement(body_el, "geom", type="box", size=_fmt(prim["half_extents"]), **common)
        _pose_attrs(g, T)
    elif kind == "sphere":
        g = ET.SubElement(body_el, "geom", type="sphere", size=repr(float(prim["radius"])), **common)
        _pose_attrs(g, T)
    elif kind == "cylinder":  # ours along y, MuJoCo's along z
        g = ET.SubElement(body_el, "geom", type="cylinder", size=_fmt([prim["radius"], 0.5 * prim["length"]]), **common)
        _pose_attrs(g, T @ _Y_TO_Z)
    elif kind == "capsule":
        a = T[:3, :3] @ np.asarray(prim["a"]) + T[:3, 3]
        b = T[:3, :3] @ np.asarray(prim["b"]) + T[:3, 3]
        ET.SubElement(body_el, "geom", type="capsule", fromto=_fmt(np.r_[a, b]), size=repr(float(prim["radius"])), **common)
    else:
        raise ValueError(f"collision shape {s['index']} ({s['link']}): unknown primitive {kind!r}")


def _obstacle(world: ET.Element, asset: ET.Element, ob: dict, k: int) -> None:
    """A scene obstacle as a static geom (the body touches it; the floor does not)."""
    T = np.asarray(ob["pose"], dtype=float)
    common = dict(name=f"obstacle_{ob.get('name') or k}", contype="0", conaffinity=str(_OBSTACLE_BIT), rgba="0.55 0.4 0.3 1")
    kind = ob["shape"]
    if kind == "box":
        g = ET.SubElement(world, "geom", type="box", size=_fmt(0.5 * np.asarray(ob["size"])), **common)
        _pose_attrs(g, T)
    elif kind == "sphere":
        g = ET.SubElement(world, "geom", type="sphere", size=repr(float(ob["radius"])), **common)
        _pose_attrs(g, T)
    elif kind in ("cylinder", "capsule"):  # scene cylinders and capsules are along z
        g = ET.SubElement(world, "geom", type=kind, size=_fmt([ob["radius"], 0.5 * ob["length"]]), **common)
        _pose_attrs(g, T)
    elif "vertices" in ob:
        mname = f"obstacle_hull{k}"
        ET.SubElement(asset, "mesh", name=mname, vertex=_fmt(ob["vertices"]))
        g = ET.SubElement(world, "geom", type="mesh", mesh=mname, **common)
        _pose_attrs(g, T)
    else:
        raise ValueError(f"obstacle {ob.get('name') or k}: shape {kind!r} has no MuJoCo counterpart here")
