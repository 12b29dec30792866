"""The peer half of bench/ik.py: placo's KinematicsSolver on the targets our Rust bench used.

Runs in placo's own virtual environment (placo pins its own Pinocchio), so it imports
nothing from multiskill. Usage:

    python _placo_peer.py TARGETS.json OUT.json [--max-iterations 200] [--tol-m 1e-6] [--tol-rad 1e-6] [--passes 1]

For each case in TARGETS.json (written by `cargo bench -p multiskill --bench ik --
--targets-out`): the URDF is loaded without its visual and collision geometry (IK needs
none, and the meshes' package:// paths would need resolving), the robot is put in our
standing configuration, every joint but the limb's is masked, the floating base too, joint
limits are on, and one frame task ("soft", weights 1, 1) pulls the limb's end link to the
target. Each target starts from the standing configuration; `solve(True)` and
`update_kinematics()` are repeated until the end link is within tol-m and tol-rad of the
target, or max-iterations. Writes per case: the time of each solve loop (the whole loop, and
only the time inside placo's `solve` and `update_kinematics`), iterations, final errors and
the limb's joint values reached.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio
import placo


def load_robot(urdf: str) -> placo.RobotWrapper:
    """The URDF without visual and collision elements."""
    root = ET.parse(urdf).getroot()
    for link in root.iter("link"):
        for tag in ("visual", "collision"):
            for e in link.findall(tag):
                link.remove(e)
    return placo.RobotWrapper("", placo.Flags.ignore_collisions, ET.tostring(root, encoding="unicode"))


def pose_error(A: np.ndarray, T: np.ndarray) -> tuple[float, float]:
    """Distance (m) and rotation angle (rad, exact near zero) between two 4×4 poses."""
    dp = float(np.linalg.norm(A[:3, 3] - T[:3, 3]))
    R = A[:3, :3].T @ T[:3, :3]
    v = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return dp, float(np.arctan2(0.5 * np.linalg.norm(v), 0.5 * (np.trace(R) - 1.0)))


def run_case(c: dict, max_iterations: int, tol_m: float, tol_rad: float, passes: int) -> dict:
    robot = load_robot(c["urdf"])
    names = list(robot.joint_names())
    missing = [j for j in c["joints"] if j not in names]
    if missing:
        raise SystemExit(f"{c['case']}: placo's model has no joints {missing}")
    q = robot.state.q.copy()
    q[:7] = c["root_xyz_quat_xyzw"]  # same free-flyer layout: x y z qx qy qz qw
    robot.state.q = q
    for name, value in c["standing_joints"].items():
        if name in names:
            robot.set_joint(name, value)
    q_standing = robot.state.q.copy()
    link = c["end_link"]
    targets = [np.array(T) for T in c["T_world_link"]]

    # The models must agree: our generating joint values give our target in placo's FK.
    worst = 0.0
    for T, vals in list(zip(targets, c["q_true"]))[:50]:
        robot.state.q = q_standing.copy()
        for name, v in zip(c["joints"], vals):
            robot.set_joint(name, v)
        robot.update_kinematics()
        worst = max(worst, *pose_error(robot.get_T_world_frame(link), T))
    if worst > 1e-9:
        raise SystemExit(f"{c['case']}: placo's FK of our generating configurations misses our targets by {worst:.2e}")

    solver = placo.KinematicsSolver(robot)
    solver.mask_fbase(True)
    for name in names:
        if name not in c["joints"]:
            solver.mask_dof(name)
    solver.enable_joint_limits(True)
    task = solver.add_frame_task(link, np.eye(4))
    task.configure("end", "soft", 1.0, 1.0)

    def reset() -> None:
        robot.state.q = q_standing.copy()
        robot.update_kinematics()

    # Warm up.
    for T in targets[:20]:
        reset()
        task.T_world_frame = T
        for _ in range(5):
            solver.solve(True)
            robot.update_kinematics()

    perf = time.perf_counter_ns

    def solve_one(T: np.ndarray):
        reset()
        task.T_world_frame = T
        inside = 0
        it = 0
        converged = False
        exception = False
        err = (float("inf"), float("inf"))
        t0 = perf()
        try:
            while it < max_iterations:
                a = perf()
                solver.solve(True)
                robot.update_kinematics()
                inside += perf() - a
                it += 1
                err = pose_error(robot.get_T_world_frame(link), T)
                if err[0] < tol_m and err[1] < tol_rad:
                    converged = True
                    break
        except RuntimeError:  # an infeasible QP
            exception = True
        return inside, perf() - t0, it, converged, err, exception

    out = {"case": c["case"], "total_ns": [], "solver_ns": [], "iterations": [], "converged": [],
           "error_m": [], "error_rad": [], "q": [], "exceptions": 0, "passes": passes}
    # Pass after pass over all targets, each target's time the fastest of its passes (as ours):
    # a burst of load on the shared machine then spoils one pass of a few targets, not a case.
    for k in range(passes):
        for i, T in enumerate(targets):
            inside, total, it, converged, err, exception = solve_one(T)
            if k == 0:
                out["total_ns"].append(total)
                out["solver_ns"].append(inside)
                out["iterations"].append(it)
                out["converged"].append(converged)
                out["error_m"].append(err[0])
                out["error_rad"].append(err[1])
                out["q"].append([float(robot.get_joint(name)) for name in c["joints"]])
                out["exceptions"] += exception
            else:
                out["total_ns"][i] = min(out["total_ns"][i], total)
                out["solver_ns"][i] = min(out["solver_ns"][i], inside)
    out["model_check_error"] = worst
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("targets")
    ap.add_argument("out")
    ap.add_argument("--max-iterations", type=int, default=200)
    ap.add_argument("--tol-m", type=float, default=1e-6)
    ap.add_argument("--tol-rad", type=float, default=1e-6)
    ap.add_argument("--passes", type=int, default=1, help="passes over the targets; each target's fastest counts")
    a = ap.parse_args()
    with open(a.targets) as f:
        data = json.load(f)
    results = []
    for c in data["cases"]:
        results.append(run_case(c, a.max_iterations, a.tol_m, a.tol_rad, max(1, a.passes)))
        print(f"  placo {c['case']}: {sum(results[-1]['converged'])}/{len(c['T_world_link'])} converged", file=sys.stderr)
    meta = {
        "placo": getattr(placo, "__version__", None) or _dist_version("placo"),
        "pinocchio": pinocchio.__version__,
        "python": sys.version.split()[0],
        "numpy": np.__version__,
        "max_iterations": a.max_iterations,
        "tol_m": a.tol_m,
        "tol_rad": a.tol_rad,
        "passes": max(1, a.passes),
    }
    with open(a.out, "w") as f:
        json.dump({"meta": meta, "cases": results}, f)


def _dist_version(name: str) -> str | None:
    try:
        from importlib.metadata import version

        return version(name)
    except Exception:
        return None


if __name__ == "__main__":
    main()
