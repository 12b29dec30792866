"""Per-call cost of kinematics and validity: multiskill (Rust, and from Python) against
Pinocchio (FK, frames, COM) and coal (collision), on the same URDFs and the same scene.

Run from the repository root with the venv active, after a release build of the extension
(``maturin develop --release``)::

    python bench/kinematics.py            # full run, ~1-2 minutes
    python bench/kinematics.py --quick    # fewer samples and repeats

Writes one JSON line per measured row to ``bench/results/kinematics.jsonl`` (appended: a
log, each line carrying the run's machine and build properties) and the table to
``bench/results/kinematics.md`` (overwritten: what bench/README.md quotes).

Method (bench/README.md says more):
- Configurations: the standing pose at the scene's placement with every joint outside the
  legs moved by up to 10 % of its range (clamped), numpy seed 1: the distribution of the
  Rust bench's ``sample_configs`` (not the same draws). Timings of validity and collision
  use only configurations we judge valid, so that every check runs to the end.
- A per-call time is the median, over rounds, of the mean time of one call over a sweep of
  the sample set (the Rust bench's method, median over batches). Batch calls are timed whole
  and divided by the number of configurations. Every round runs every measurement once, in
  turn, ours and the peers', so that load from other processes falls on all alike.
- Pinocchio and coal are called from Python, one call per configuration: each time includes
  one crossing into C++, measured separately as the cost of the same call on a model with
  only the free-flyer joint.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Callable, Dict, List, Optional, Tuple

import numpy as np

import multiskill as ms
from multiskill import _native

from _runinfo import base_properties

REPO = Path(__file__).resolve().parent.parent
SCENE = REPO / "examples" / "table_reach.toml"
RESULTS = REPO / "bench" / "results"
SEED = 1
SPREAD = 0.1

#: Options that leave only the collision tests (self, scene obstacles, floor) and the
#: kinematics they need: what coal is asked to do.
COLLISION_ONLY = {"joint_limits": False, "support": False, "balance": False}


# --- timing ----------------------------------------------------------------------------------


Task = Tuple[Callable[[], object], int]


def sweep(f: Callable[[object], object], items: List[object]) -> Task:
    """A task calling `f` once per item: (the sweep, the number of calls)."""

    def run() -> None:
        for it in items:
            f(it)

    return run, len(items)


def round_robin_ns(tasks: Dict[str, Task], rounds: int) -> Dict[str, float]:
    """ns per call (or per configuration) of each task: every round runs each task once, in
    turn; the figure is the median over rounds of the task's time divided by its count.
    Round-robin rather than one measurement after another, so that a burst of load from other
    processes falls on every measurement alike."""
    for f, _ in tasks.values():
        f()  # warm up
    per: Dict[str, List[float]] = {k: [] for k in tasks}
    for _ in range(rounds):
        for k, (f, n) in tasks.items():
            gc.disable()
            t = time.perf_counter_ns()
            f()
            per[k].append((time.perf_counter_ns() - t) / n)
            gc.enable()
    return {k: statistics.median(v) for k, v in per.items()}


# --- run properties --------------------------------------------------------------------------


def run_properties(profile: str, quick: bool) -> Dict[str, object]:
    import coal
    import pinocchio as pin

    return {
        **base_properties(),
        "numpy": np.__version__,
        "pinocchio": pin.__version__,
        "coal": coal.__version__,
        "multiskill": ms.__version__,
        "extension_build": profile,
        "rust_bench_build": "cargo bench (profile bench = release, thin LTO)",
        "quick": quick,
        "seed": SEED,
        "spread": SPREAD,
    }


def build_profile() -> str:
    f = getattr(_native, "_build_profile", None)
    return f() if f is not None else "unknown"


# --- configurations --------------------------------------------------------------------------


def sample_configs(h: ms.Humanoid, scene: ms.Scene, n: int, rng: np.random.Generator) -> np.ndarray:
    """Standing at the scene's placement, every non-leg joint moved by up to SPREAD of its
    range (ranges clamped to ±3.2 rad first), clamped to the limits."""
    p = scene.placement
    x, y = p["position"] if p else (0.0, 0.0)
    yaw = p["yaw"] if p else 0.0
    q0 = h.standing_at(x, y, yaw)
    lo, hi = h.joint_limits()
    legs = set(h.limb_joints("left_leg")) | set(h.limb_joints("right_leg"))
    idx = np.array([i for i in range(7, h.nq) if i not in legs])
    jl, jh = np.maximum(lo[idx], -3.2), np.minimum(hi[idx], 3.2)
    Q = np.tile(q0, (n, 1))
    Q[:, idx] += rng.uniform(-1.0, 1.0, (n, len(idx))) * SPREAD * (jh - jl)
    Q[:, idx] = np.clip(Q[:, idx], jl, jh)
    return Q


# --- the Rust bench --------------------------------------------------------------------------


def rust_bench(h: ms.Humanoid, name: str, runs: int) -> Optional[Dict[str, object]]:
    """Runs `cargo bench -p multiskill --bench kinematics -- MODEL SCENE` `runs` times; its
    JSON with every `*_ns` field the minimum over the runs (each already a median: the
    minimum is the run least disturbed by other processes on a shared machine), or None."""
    model = name if h.urdf_path is None else f"{h.urdf_path}:{h.limbs_path}"
    cmd = ["cargo", "bench", "-q", "-p", "multiskill", "--bench", "kinematics", "--", model, str(SCENE)]
    results = []
    for _ in range(runs):
        try:
            out = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=900)
        except (OSError, subprocess.TimeoutExpired) as e:
            print(f"  note: Rust bench not run ({e})", file=sys.stderr)
            return None
        if out.returncode != 0:
            print(f"  note: Rust bench failed:\n{out.stderr[-2000:]}", file=sys.stderr)
            return None
        js = [json.loads(line) for line in out.stdout.splitlines() if line.startswith("{")]
        if not js:
            print("  note: Rust bench printed no JSON", file=sys.stderr)
            return None
        results.append(js[-1])
    best = dict(results[0])
    for k in best:
        if k.endswith("_ns"):
            best[k] = min(r[k] for r in results)
    best["runs"] = runs
    best["runs_ns"] = {k: [r[k] for r in results] for k in best if k.endswith("_ns")}
    return best


# --- Pinocchio and coal ----------------------------------------------------------------------


def pin_model(h: ms.Humanoid, urdf: str):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf, pin.JointModelFreeFlyer())
    names = h.joint_names
    if sorted(model.names[2:]) != sorted(names):
        raise SystemExit(f"{h.name}: Pinocchio's joints differ from ours")
    return model


def to_pin(h: ms.Humanoid, model, Q: np.ndarray) -> np.ndarray:
    """Our configurations (rows) as Pinocchio's (same root, joints by name)."""
    import pinocchio as pin

    QP = np.tile(pin.neutral(model), (len(Q), 1))
    QP[:, :7] = Q[:, :7]
    for k, name in enumerate(h.joint_names):
        j = model.joints[model.getJointId(name)]
        v = Q[:, 7 + k]
        if j.nq == 1:
            QP[:, j.idx_q] = v
        else:  # continuous joint: (cos, sin)
            QP[:, j.idx_q], QP[:, j.idx_q + 1] = np.cos(v), np.sin(v)
    return QP


def _se3(T: np.ndarray):
    import pinocchio as pin

    return pin.SE3(np.ascontiguousarray(T[:3, :3]), np.ascontiguousarray(T[:3, 3]))


def _capsule_pose(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """T placing a z-axis capsule centred at the origin onto segment a-b."""
    import pinocchio as pin

    T = np.eye(4)
    T[:3, 3] = 0.5 * (a + b)
    d = b - a
    if np.linalg.norm(d) > 1e-12:
        T[:3, :3] = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), d / np.linalg.norm(d)).matrix()
    return T


def coal_shape(s: Dict[str, object]):
    """A coal shape and T_shape_coal for one of our shape dicts (`collision_shapes()`)."""
    import coal

    if s["kind"] == "capsule":
        a, b = s["a"], s["b"]
        return coal.Capsule(s["radius"], float(np.linalg.norm(b - a))), _capsule_pose(a, b)
    prim = s["primitive"]
    if prim is None:  # convex hull: its vertices and triangles as they are
        verts = coal.StdVec_Vec3s()
        verts.extend(np.asarray(v, dtype=float) for v in s["vertices"])
        tris = coal.StdVec_Triangle()
        tris.extend(coal.Triangle(int(t[0]), int(t[1]), int(t[2])) for t in s["triangles"])
        return coal.Convex(verts, tris), np.eye(4)
    kind = prim["type"]
    if kind == "box":
        return coal.Box(*(2.0 * prim["half_extents"])), np.eye(4)
    if kind == "sphere":
        return coal.Sphere(prim["radius"]), np.eye(4)
    if kind == "cylinder":  # ours along y, coal's along z: Rx(-90°) maps z to y
        R = np.eye(4)
        R[1:3, 1:3] = [[0.0, 1.0], [-1.0, 0.0]]
        return coal.Cylinder(prim["radius"], prim["length"]), R
    if kind == "capsule":
        return coal.Capsule(prim["radius"], float(np.linalg.norm(prim["b"] - prim["a"]))), _capsule_pose(prim["a"], prim["b"])
    raise ValueError(f"no coal shape for {kind}")


def coal_obstacle(o: Dict[str, object]):
    import coal

    kind = o["shape"]
    if kind == "box":
        return coal.Box(*o["size"])
    if kind == "sphere":
        return coal.Sphere(o["radius"])
    if kind == "capsule":  # both along local z, `length` the straight part
        return coal.Capsule(o["radius"], o["length"])
    if kind == "cylinder":
        return coal.Cylinder(o["radius"], o["length"])
    if kind == "mesh":
        pts = coal.StdVec_Vec3s()
        pts.extend(np.asarray(v, dtype=float) for v in o["vertices"])
        return coal.Convex.convexHull(pts, False, None)
    raise ValueError(f"no coal shape for obstacle {kind}")


def collision_world(h: ms.Humanoid, scene: ms.Scene, model, urdf_meshes: Optional[str] = None):
    """A GeometryModel holding our body shapes (or, with `urdf_meshes` = the package share
    folder, the URDF's own collision meshes for the same links), the scene's obstacles and
    the floor on the universe, and exactly our pairs: our self pairs, every body shape
    against every obstacle, and every shape not carried by a foot against the floor (our
    checker skips the supporting feet's shapes; it allows 1 mm of depth: the floor
    half-space is z <= -0.001)."""
    import coal
    import pinocchio as pin

    shapes = h.collision_shapes()
    gm = pin.GeometryModel()
    ids: List[int] = []
    if urdf_meshes is None:
        for s in shapes:
            fid = model.getFrameId(s["body_frame"])
            f = model.frames[fid]
            geom, T_shape_coal = coal_shape(s)
            placement = f.placement * _se3(s["placement"] @ T_shape_coal)
            ids.append(gm.addGeometryObject(pin.GeometryObject(f"shape_{s['index']}", f.parentJoint, fid, placement, geom)))
        kind = "our shapes"
    else:
        full = pin.buildGeomFromUrdf(model, h.urdf_path, pin.GeometryType.COLLISION, package_dirs=[urdf_meshes])
        by_link: Dict[str, List[int]] = {}
        for g, go in enumerate(full.geometryObjects):
            by_link.setdefault(model.frames[go.parentFrame].name, []).append(g)
        used: Dict[str, int] = {}
        for s in shapes:
            k = used.get(s["link"], 0)
            used[s["link"]] = k + 1
            go = full.geometryObjects[by_link[s["link"]][k]]
            ids.append(gm.addGeometryObject(pin.GeometryObject(go)))
        kind = "URDF collision meshes (BVH)"
    obstacles = []
    for o in scene.obstacle_dicts:
        obstacles.append(gm.addGeometryObject(pin.GeometryObject(f"obstacle_{o['name']}", 0, 0, _se3(o["pose"]), coal_obstacle(o))))
    floor = None
    if scene.floor:
        floor = gm.addGeometryObject(pin.GeometryObject("floor", 0, 0, pin.SE3.Identity(), coal.Halfspace(np.array([0.0, 0.0, 1.0]), -0.001)))
    # a foot is the body its leg's last joint moves, and what hangs from it
    foot_joints = [model.getJointId(h.limb_info(leg)["joints"][-1]) for leg in ("left_leg", "right_leg")]
    carried = set()
    for j in foot_joints:
        carried |= set(model.subtrees[j])
    for i, j in h.self_collision_pairs():
        gm.addCollisionPair(pin.CollisionPair(ids[i], ids[j]))
    for i in ids:
        for o in obstacles:
            gm.addCollisionPair(pin.CollisionPair(i, o))
    n_floor = 0
    if floor is not None:
        for k, i in enumerate(ids):
            if gm.geometryObjects[i].parentJoint not in carried:
                gm.addCollisionPair(pin.CollisionPair(i, floor))
                n_floor += 1
    return gm, {"geometry": kind, "pairs": len(gm.collisionPairs), "self_pairs": len(h.self_collision_pairs()),
                "obstacle_pairs": len(ids) * len(obstacles), "floor_pairs": n_floor}


def cull_stats(h: ms.Humanoid, Q: np.ndarray) -> Dict[str, float]:
    """How many self pairs pass the bounding-sphere test (and so reach the exact test), mean
    over `Q`; and the shapes' vertex counts."""
    shapes = h.collision_shapes()
    frames = sorted({s["body_frame"] for s in shapes})
    T = h.fk_batch(Q, frames)  # (n, k, 4, 4)
    col = {f: k for k, f in enumerate(frames)}
    centers = np.stack([np.einsum("nij,j->ni", T[:, col[s["body_frame"]], :3, :3], s["bound_center"]) + T[:, col[s["body_frame"]], :3, 3]
                        for s in shapes], axis=1)
    radii = np.array([s["bound_radius"] for s in shapes])
    pairs = np.array(h.self_collision_pairs())
    d = np.linalg.norm(centers[:, pairs[:, 0]] - centers[:, pairs[:, 1]], axis=2)
    passing = (d <= radii[pairs[:, 0]] + radii[pairs[:, 1]]).sum(axis=1)
    nv = [len(s["vertices"]) for s in shapes if s["kind"] == "convex" and s["vertices"] is not None]
    return {"self_pairs": len(pairs), "self_pairs_past_sphere_test_mean": float(passing.mean()),
            "capsules": sum(s["kind"] == "capsule" for s in shapes), "hulls": len(nv),
            "hull_vertices_median": float(np.median(nv)) if nv else 0.0, "hull_vertices_max": max(nv) if nv else 0}


# --- one model -------------------------------------------------------------------------------


def bench_model(name: str, args, props: Dict[str, object]) -> List[Dict[str, object]]:
    import pinocchio as pin

    h = ms.Humanoid.builtin(name) if name in ms.Humanoid.builtin_models else ms.Humanoid.robot(name)
    urdf = str(ms.models.builtin_urdf_path(name)) if h.urdf_path is None else h.urdf_path
    scene = ms.Scene.load(SCENE)
    rng = np.random.default_rng(SEED)
    n_loop, n_batch, reps = (256, 2000, 3) if args.quick else (1024, 10000, 7)
    print(f"{name}: {h.dof} DOF, {len(h.frame_names)} frames, {len(h.collision_shapes())} shapes, "
          f"{len(h.self_collision_pairs())} self pairs; scene {SCENE.name} ({len(scene.obstacle_dicts)} obstacles)", flush=True)

    # Samples; the valid ones (by our full validity) for validity and collision timings.
    pool = sample_configs(h, scene, 4 * n_batch, rng)
    verdict = scene.check_batch(h, pool).valid
    valid_fraction = float(verdict.mean())
    Qv = pool[verdict][:n_batch]
    if len(Qv) < n_batch:
        print(f"  note: only {len(Qv)} valid samples of {len(pool)}", file=sys.stderr)
    Qs = pool[:n_loop]  # for FK and COM: the samples as drawn
    Qv_loop = list(Qv[:n_loop])

    rows: List[Dict[str, object]] = []
    load_start = os.getloadavg()[0]

    def row(op: str, **kw) -> None:
        r = {"model": name, "operation": op, **kw, **load}
        rows.append(r)

    # -- Rust
    rust = None if args.no_rust else rust_bench(h, name, 1 if args.quick else 2)
    if rust:
        print(f"  Rust bench: fk {rust['fk_ns']:.0f} ns, validity {rust['validity_ns']:.0f} ns "
              f"({100 * rust['validity_valid_fraction']:.0f} % of its samples valid)", flush=True)

    # -- Pinocchio and coal: the same URDF; our body shapes, the scene, the floor, our pairs
    model = pin_model(h, urdf)
    data = model.createData()
    QPs = list(to_pin(h, model, Qs))
    QPv = to_pin(h, model, Qv)
    gm, ginfo = collision_world(h, scene, model)
    gd = gm.createData()
    # one crossing into C++: forwardKinematics on a model with only the free-flyer joint
    m0 = pin.Model()
    m0.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "root")
    d0 = m0.createData()
    q0s = [pin.neutral(m0)] * len(QPs)
    com_err = max(float(np.linalg.norm(h.com(q) - pin.centerOfMass(model, data, qp))) for q, qp in zip(Qs[:20], QPs[:20]))

    def fk_frames(q):
        pin.forwardKinematics(model, data, q)
        pin.updateFramePlacements(model, data)

    # -- every measurement, timed round-robin (one sweep of each per round, median over
    # rounds), so that load from other processes falls on ours and the peers alike
    nb = len(Qv)
    Qbd = Qv[: max(1, nb // 5)]  # the breakdown: a fifth of the batch is plenty
    off = {k: False for k in ("joint_limits", "self_collision", "obstacles", "floor", "support", "balance")}
    parts = [("joint limits", ["joint_limits"]), ("support + balance", ["support", "balance"]), ("floor", ["floor"]),
             ("self-collision", ["self_collision"]), ("obstacles", ["obstacles"])]
    tasks: Dict[str, Task] = {
        "ours_fk": sweep(h.fk, list(Qs)),
        "ours_fk_batch": (lambda: h.fk_batch(Qv), nb),
        "ours_com": sweep(h.com, list(Qs)),
        "ours_com_batch": (lambda: h.com_batch(Qv), nb),
        "ours_valid": sweep(lambda q: scene.check(h, q), Qv_loop),
        "ours_valid_batch": (lambda: scene.check_batch(h, Qv), nb),
        "ours_coll": sweep(lambda q: scene.check(h, q, options=COLLISION_ONLY), Qv_loop),
        "ours_coll_batch": (lambda: scene.check_batch(h, Qv, options=COLLISION_ONLY), nb),
        "base": (lambda: scene.check_batch(h, Qbd, options=off), len(Qbd)),
        "pin_fk": sweep(lambda q: pin.forwardKinematics(model, data, q), QPs),
        "pin_frames": sweep(fk_frames, QPs),
        "pin_frames1": sweep(lambda q: pin.framesForwardKinematics(model, data, q), QPs),
        "pin_com": sweep(lambda q: pin.centerOfMass(model, data, q), QPs),
        "crossing": sweep(lambda q: pin.forwardKinematics(m0, d0, q), q0s),
        "coal": sweep(lambda q: pin.computeCollisions(model, data, gm, gd, q, True), list(QPv[:n_loop])),
    }
    for label, keys in parts:
        o = dict(off, **{k: True for k in keys})
        tasks[label] = ((lambda o=o: scene.check_batch(h, Qbd, options=o)), len(Qbd))
    if name == "romeo" and not args.no_meshes:
        share = h.urdf_path.split("/example-robot-data/")[0]
        gm2, ginfo2 = collision_world(h, scene, model, urdf_meshes=share)
        gd2 = gm2.createData()
        tasks["coal_meshes"] = sweep(lambda q: pin.computeCollisions(model, data, gm2, gd2, q, True), list(QPv[: max(8, n_loop // 16)]))
    t = round_robin_ns(tasks, reps)
    ours_fk, ours_fk_batch, ours_com, ours_com_batch = t["ours_fk"], t["ours_fk_batch"], t["ours_com"], t["ours_com_batch"]
    ours_valid, ours_valid_batch, ours_coll, ours_coll_batch = t["ours_valid"], t["ours_valid_batch"], t["ours_coll"], t["ours_coll_batch"]
    pin_fk, pin_frames, pin_frames1, pin_com, crossing, coal_t = (t[k] for k in ("pin_fk", "pin_frames", "pin_frames1", "pin_com", "crossing", "coal"))
    base = t["base"]
    breakdown = {"base (FK, shape placement, COM, feet, mode)": base}
    breakdown.update({label: t[label] - base for label, _ in parts})
    culling = cull_stats(h, Qv[:256])

    # agreement on all the samples (valid or not), collision tests only
    Qa = pool[: n_loop * 2]
    ours_free = scene.check_batch(h, Qa, options=COLLISION_ONLY).valid
    ours_valid_a = scene.check_batch(h, Qa).valid
    coal_free = np.array([not pin.computeCollisions(model, data, gm, gd, q, True) for q in to_pin(h, model, Qa)])
    agree = float(np.mean(ours_free == coal_free))
    # coal warm-starts GJK and its hill-climbing support search from the previous call's
    # result for each pair (kept in GeometryData); from a fresh GeometryData per sample:
    coal_free_fresh = np.array([not pin.computeCollisions(model, data, gm, gm.createData(), q, True) for q in to_pin(h, model, Qa)])
    agree_fresh = float(np.mean(ours_free == coal_free_fresh))
    disagree = [int(i) for i in np.nonzero(ours_free != coal_free)[0][:5]]
    if disagree:
        r = scene.check(h, Qa[disagree[0]], options=COLLISION_ONLY)
        print(f"  note: coal and we disagree on {int(np.sum(ours_free != coal_free))} of {len(Qa)} samples; "
              f"first: sample {disagree[0]}, ours: {r.reason or 'free'}", file=sys.stderr)

    common = {"n_configs_loop": len(Qv_loop), "n_configs_batch": int(len(Qv)), "sample_valid_fraction": valid_fraction}
    load = {"load_avg_1min_model_start": load_start, "load_avg_1min_model_end": os.getloadavg()[0]}
    rust_get = (lambda k: rust.get(k)) if rust else (lambda k: None)
    row("FK (bodies)", rust_ns=rust_get("fk_ns"), py_call_ns=None, py_batch_ns=None, peer="pinocchio forwardKinematics",
        peer_ns=pin_fk, peer_crossing_ns=crossing, bodies=rust_get("bodies"), pin_joints=model.njoints)
    row("FK + all frames", rust_ns=rust_get("fk_all_frames_ns"), py_call_ns=ours_fk, py_batch_ns=ours_fk_batch,
        peer="pinocchio forwardKinematics + updateFramePlacements", peer_ns=pin_frames, peer_crossing_ns=crossing,
        peer_one_call_ns=pin_frames1, frames=len(h.frame_names), pin_frames=model.nframes,
        note="ours from Python returns every frame as (4, 4) arrays (a dict per call; one (n, k, 4, 4) array per batch); Pinocchio's results stay in its Data")
    row("FK + COM", rust_ns=rust_get("fk_com_ns"), py_call_ns=ours_com, py_batch_ns=ours_com_batch, peer="pinocchio centerOfMass",
        peer_ns=pin_com, peer_crossing_ns=crossing, com_max_diff_m=com_err)
    row("validity (full)", rust_ns=rust_get("validity_ns"), rust_standing_ns=rust_get("validity_standing_ns"),
        rust_valid_fraction=rust_get("validity_valid_fraction"), py_call_ns=ours_valid, py_batch_ns=ours_valid_batch,
        peer=None, peer_ns=None, breakdown_batch_ns=breakdown, culling=culling, rust_bench=rust, **common,
        note="Rust: all its samples (valid or not); Python: valid configurations only")
    row("collision (self + obstacles + floor)", rust_ns=None, py_call_ns=ours_coll, py_batch_ns=ours_coll_batch,
        peer="coal via pinocchio computeCollisions (FK + placements + pairs, stop at first)", peer_ns=coal_t,
        peer_crossing_ns=crossing, coal=ginfo, agreement=agree, agreement_fresh_state=agree_fresh, agreement_samples=len(Qa),
        agreement_full_validity=float(np.mean(ours_valid_a == coal_free)), **common)

    if "coal_meshes" in t:
        coal2 = t["coal_meshes"]
        coal2_free = np.array([not pin.computeCollisions(model, data, gm2, gd2, q, True) for q in to_pin(h, model, Qa[: n_loop // 2])])
        row("collision, URDF meshes", rust_ns=None, py_call_ns=ours_coll, py_batch_ns=ours_coll_batch,
            peer="coal, the URDF's collision meshes (BVH), same pairs", peer_ns=coal2, peer_crossing_ns=crossing, coal=ginfo2,
            agreement=float(np.mean(ours_free[: n_loop // 2] == coal2_free)), agreement_samples=int(n_loop // 2), **common,
            note="different geometry (meshes, not their hulls): agreement is informative only")

    for r in rows:
        r["run"] = props
    return rows


# --- output ----------------------------------------------------------------------------------


def _fmt(ns: Optional[float]) -> str:
    if ns is None:
        return "—"
    if ns >= 1e6:
        return f"{ns / 1e6:.2f} ms"
    if ns >= 1e3:
        return f"{ns / 1e3:.2f} µs"
    return f"{ns:.0f} ns"


def _ratio(a: Optional[float], b: Optional[float]) -> str:
    return "—" if a is None or b is None or b <= 0 else f"{a / b:.1f}×"


def table(rows: List[Dict[str, object]]) -> str:
    head = ("| operation | model | ours, Rust | ours, Python per call | ours, Python batch (per config) | batch ÷ loop speed-up "
            "| peer (from Python, per call) | peer ÷ ours Rust | peer ÷ ours batch |")
    out = [head, "|" + "---|" * 9]
    for r in rows:
        peer = "—" if r["peer"] is None else f"{_fmt(r['peer_ns'])} ({r['peer']})"
        out.append(
            f"| {r['operation']} | {r['model']} | {_fmt(r['rust_ns'])} | {_fmt(r['py_call_ns'])} | {_fmt(r['py_batch_ns'])} "
            f"| {_ratio(r['py_call_ns'], r['py_batch_ns'])} | {peer} | {_ratio(r['peer_ns'], r['rust_ns'])} "
            f"| {_ratio(r['peer_ns'], r['py_batch_ns'])} |"
        )
    return "\n".join(out)


def breakdown_table(rows: List[Dict[str, object]]) -> str:
    vrows = [r for r in rows if r["operation"] == "validity (full)"]
    if not vrows:
        return ""
    labels = list(vrows[0]["breakdown_batch_ns"])
    out = ["| part of a valid configuration's check | " + " | ".join(r["model"] for r in vrows) + " |", "|---|" + "---|" * len(vrows)]
    for lab in labels:
        out.append(f"| {lab} | " + " | ".join(_fmt(max(0.0, r["breakdown_batch_ns"][lab])) for r in vrows) + " |")
    out.append("| all (check_batch) | " + " | ".join(_fmt(r["py_batch_ns"]) for r in vrows) + " |")
    return "\n".join(out)


def agreement_lines(rows: List[Dict[str, object]]) -> str:
    out = []
    for r in rows:
        if "agreement" in r:
            c = r["coal"]
            out.append(f"- {r['model']}, {c['geometry']}: {c['pairs']} pairs ({c['self_pairs']} self, {c['obstacle_pairs']} obstacle, "
                       f"{c['floor_pairs']} floor); coal and we agree on collision-free / colliding for "
                       f"{100 * r['agreement']:.1f} % of {r['agreement_samples']} samples"
                       + (f" ({100 * r['agreement_fresh_state']:.1f} % with coal started afresh for each sample)"
                          if "agreement_fresh_state" in r else ""))
        if "culling" in r:
            c = r["culling"]
            out.append(f"- {r['model']}: {c['capsules']} capsules, {c['hulls']} convex hulls (median {c['hull_vertices_median']:.0f}, "
                       f"max {c['hull_vertices_max']} vertices); of {c['self_pairs']} self pairs, "
                       f"{c['self_pairs_past_sphere_test_mean']:.1f} on average pass the bounding-sphere test")
    return "\n".join(out)


def main(argv: Optional[List[str]] = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer samples and repeats (a smoke run; numbers are rougher)")
    ap.add_argument("--models", default="human,romeo", help="comma-separated: built-in names or robot names (default human,romeo)")
    ap.add_argument("--no-rust", action="store_true", help="skip the cargo bench")
    ap.add_argument("--no-meshes", action="store_true", help="skip coal on Romeo's URDF meshes")
    ap.add_argument("--allow-debug", action="store_true", help="time a debug build anyway (results are marked)")
    ap.add_argument("--out", type=Path, default=RESULTS, help="results folder (default bench/results)")
    args = ap.parse_args(argv)

    profile = build_profile()
    if profile != "release":
        msg = (f"the multiskill extension is a {profile} build: timings would measure the build, not the code. "
               "Rebuild with `maturin develop --release`")
        if not args.allow_debug:
            print(f"error: {msg} (or pass --allow-debug).", file=sys.stderr)
            return 2
        print(f"warning: {msg}; results are marked extension_build={profile!r}.", file=sys.stderr)
    try:
        import coal  # noqa: F401
        import pinocchio  # noqa: F401
    except ImportError as e:
        print(f"error: the peers are missing ({e}): pip install pin", file=sys.stderr)
        return 2

    props = run_properties(profile, args.quick)
    t0 = time.time()
    rows: List[Dict[str, object]] = []
    for name in [m.strip() for m in args.models.split(",") if m.strip()]:
        try:
            rows += bench_model(name, args, props)
        except ms.MissingPackageError as e:
            print(f"note: {name} skipped: {e}", file=sys.stderr)
    props["load_avg_1min_end"] = os.getloadavg()[0]
    props["wall_s"] = round(time.time() - t0, 1)

    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "kinematics.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps(r, default=float) + "\n")
    md = "\n\n".join(
        [
            "# Kinematics and validity: per-call cost",
            f"Written by `python bench/kinematics.py{' --quick' if args.quick else ''}` on {props['date']} "
            f"(commit {str(props['git_commit'])[:10]}{'+dirty' if props['git_dirty'] else ''}), extension build: "
            f"**{profile}**; {props['cpu']}, {props['cores']} cores (load {props['load_avg_1min_start']:.1f} at start, "
            f"{props['load_avg_1min_end']:.1f} at end); Python {props['python']}, numpy {props['numpy']}, "
            f"pin {props['pinocchio']}, coal {props['coal']}. Medians; scene `examples/table_reach.toml`. "
            "Ours, Rust: `cargo bench -p multiskill --bench kinematics` (its validity figure is over all its "
            "samples, valid or not; the minimum of its medians over "
            f"{'one run' if args.quick else 'two runs'}). Ours, Python: one call per configuration over "
            f"{max((r.get('n_configs_loop', 0) for r in rows), default=0):,}, and the batch call on "
            f"{max((r.get('n_configs_batch', 0) for r in rows), default=0):,} valid configurations, per configuration. "
            "Method and caveats: bench/README.md.",
            table(rows),
            "One call into Pinocchio from Python (forwardKinematics on a free-flyer-only model), part of every peer "
            "figure above, and the load average while each model ran (other processes share the 2 cores): "
            + "; ".join(f"{r['model']} {_fmt(r['peer_crossing_ns'])}, load {r['load_avg_1min_model_start']:.1f}–"
                        f"{r['load_avg_1min_model_end']:.1f}" for r in rows if r["operation"] == "FK (bodies)") + ".",
            "## Where our validity time goes (batch, valid configurations; each test alone on top of the base)",
            breakdown_table(rows),
            "## coal against us, and what our self-collision test sees",
            agreement_lines(rows),
        ]
    )
    (args.out / "kinematics.md").write_text(md + "\n")
    print()
    print(table(rows))
    print()
    print(breakdown_table(rows))
    print()
    print(agreement_lines(rows))
    print(f"\nwrote {args.out / 'kinematics.jsonl'} (appended) and {args.out / 'kinematics.md'}; {props['wall_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
