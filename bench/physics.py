"""Physics benchmark (issue 17): every shipped scene (examples/*.toml, examples/walking/*.toml) × 10 seeds, each scene's
own model, checked in MuJoCo (multiskill.physics).

    python bench/physics.py              # from the repository root (~20-40 minutes)
    python bench/physics.py --seeds 3    # a quicker look

Per plan: the quasi-static check at the plan's own timing (static and dynamic residuals,
friction and centre-of-pressure margins, the speed limit), then a PD replay at 1 kHz twice:
the baseline at the plan's own timing, and at the timing the automatic slowdown gives (the
plan's own when it passes; else slowed by its speed limit × 1.1 until it does). Reported per
scene: the fraction that stays up, with the hand within 2 cm of the target at the end, both
ways; the hand error at the end (median, worst); the worst base residual; the least friction
margin; the fraction passing quasi-static at its own timing and the slowdowns needed; the
simulation's speed against real time (median). The targets (the issue's): >= 95 % stay up
with the hand within 2 cm (100 % for hoap3), every plan passes quasi-static at its own timing
or after the slowdown, simulation >= 10x real time.

Results: bench/results/physics.md (table) and physics.jsonl (one line per plan + run info).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _runinfo import base_properties  # noqa: E402

import multiskill as ms  # noqa: E402
from multiskill.physics import Sim, quasi_static, speed_limit_slowdown  # noqa: E402
from multiskill.physics.replay import replay  # noqa: E402
from multiskill.physics import _task_hand, slowed_trajectory, REPLAY_FPS  # noqa: E402

REPO = Path(__file__).resolve().parent.parent
OUT = REPO / "bench" / "results"
HAND_TARGET_M = 0.02


def model_of(scene):
    m = scene.placement["model"]
    name = m.get("builtin") or m.get("name")
    return ms.Humanoid.builtin(name) if name in ("human", "hoap3") else ms.Humanoid.robot(name)


def run_plan(scene_path, h, scene, sim, seed, time_limit):
    t0 = time.perf_counter()
    p = ms.plan(h, scene, seed=seed, time_limit=time_limit)
    row = {"scene": scene_path.name, "model": h.name, "seed": seed, "status": p.status, "plan_s": time.perf_counter() - t0}
    if not p.solved:
        return row
    qs = quasi_static(p, sim=sim)
    k = speed_limit_slowdown(qs)
    row.update({f"qs_{key}": v for key, v in qs.summary().items()})
    slowdown = 1.0 if k is None else k
    if k is not None and k > 1.0:
        # The check once more at the slowed timing (the speed limit is found to 1.6 %).
        again = quasi_static(p, sim=sim, slowdown=slowdown)
        row["qs_after_slowdown_passes"] = again.passes_dynamic
        row["worst_dynamic_residual_after"] = max(again.summary()["worst_dynamic_residual_force"], again.summary()["worst_dynamic_residual_torque"])
    else:
        row["qs_after_slowdown_passes"] = qs.passes_dynamic
    row["slowdown"] = slowdown
    hand, target = _task_hand(p, p.trajectory(10.0))
    for label, factor in (("own", 1.0), ("slowed", slowdown)):
        if label == "slowed" and factor == 1.0:
            row.update({key.replace("own_", "slowed_"): v for key, v in list(row.items()) if key.startswith("own_")})
            continue
        fine = p.trajectory(min(ms._native.MAX_FPS, REPLAY_FPS / factor))
        r = replay(sim, slowed_trajectory(fine, factor), hand, target)
        row[f"{label}_fell"] = r.fell
        row[f"{label}_hand_error_end"] = r.hand_error_end
        row[f"{label}_foot_slip"] = max(r.foot_slip.values())
        row[f"{label}_max_com_error"] = r.max_com_error
        row[f"{label}_realtime"] = r.realtime_factor
    return row


def med(xs):
    xs = [x for x in xs if x is not None]
    return statistics.median(xs) if xs else float("nan")


def table(rows):
    by_scene = {}
    for r in rows:
        by_scene.setdefault((r["scene"], r["model"]), []).append(r)
    lines = [
        "| scene | model | solved | stay up, own timing | stay up + hand ≤ 2 cm, own | stay up + hand ≤ 2 cm, slowed | hand error end (median / worst), slowed | worst base residual (static / dynamic, own) | least friction margin (dynamic) | QS passes at own timing | slowdown (median / max) | QS passes after slowdown | sim speed × real time (median) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    tot = {"n": 0, "up_hand_own": 0, "up_hand_slowed": 0, "qs_own": 0, "qs_after": 0}
    for (scene, model), rs in sorted(by_scene.items()):
        solved = [r for r in rs if r["status"] == "solved"]
        n = len(solved)
        if n == 0:
            lines.append(f"| {scene} | {model} | 0/{len(rs)} | | | | | | | | | | |")
            continue
        ok = lambda r, lab: (not r[f"{lab}_fell"]) and r[f"{lab}_hand_error_end"] is not None and r[f"{lab}_hand_error_end"] <= HAND_TARGET_M  # noqa: E731
        up_own = sum(not r["own_fell"] for r in solved)
        uh_own = sum(ok(r, "own") for r in solved)
        uh_sl = sum(ok(r, "slowed") for r in solved)
        qs_own = sum(bool(r["qs_passes_dynamic"]) for r in solved)
        qs_after = sum(bool(r["qs_after_slowdown_passes"]) for r in solved)
        he = [r["slowed_hand_error_end"] for r in solved if r["slowed_hand_error_end"] is not None]
        res_s = max(max(r["qs_worst_residual_force"], r["qs_worst_residual_torque"]) for r in solved)
        res_d = max(max(r["qs_worst_dynamic_residual_force"], r["qs_worst_dynamic_residual_torque"]) for r in solved)
        fm = min(r["qs_dynamic_friction_margin"] for r in solved)
        sl = [r["slowdown"] for r in solved]
        rt = med([r["slowed_realtime"] for r in solved])
        lines.append(
            f"| {scene} | {model} | {n}/{len(rs)} | {up_own}/{n} | {uh_own}/{n} | {uh_sl}/{n} | "
            f"{1000 * med(he):.1f} / {1000 * max(he):.1f} mm | {res_s:.1e} / {res_d:.1e} | {fm:.2f} | {qs_own}/{n} | "
            f"{med(sl):.2f} / {max(sl):.2f} | {qs_after}/{n} | {rt:.0f} |"
        )
        tot["n"] += n
        tot["up_hand_own"] += uh_own
        tot["up_hand_slowed"] += uh_sl
        tot["qs_own"] += qs_own
        tot["qs_after"] += qs_after
    n = max(tot["n"], 1)
    lines.append(
        f"| **all** | | {tot['n']} | | {tot['up_hand_own']}/{tot['n']} ({100 * tot['up_hand_own'] / n:.0f} %) | "
        f"{tot['up_hand_slowed']}/{tot['n']} ({100 * tot['up_hand_slowed'] / n:.0f} %) | | | | {tot['qs_own']}/{tot['n']} | | {tot['qs_after']}/{tot['n']} | |"
    )
    return "\n".join(lines)


def write_md(rows, args, info, done):
    md = [
        "# Physics benchmark (issue 17)",
        "",
        f"`python bench/physics.py --seeds {args.seeds}`; MuJoCo {info['mujoco']}; commit {(info.get('git_commit') or '')[:7]}; {info.get('date')}; {info.get('cpu')}.",
        "",
        "Every shipped scene × seeds 0..n-1, the scene's model. \"own\": the PD replay at the plan's own",
        "timing (the baseline); \"slowed\": at the timing the automatic slowdown gives (the plan's own",
        "when it passes the quasi-static check). Residuals are fractions of body weight (force) and",
        "of weight × leg length (torque); the pass limit is 1e-4. Friction margin: 1 − (tangential /",
        "normal) / μ of the least-force contact distribution, μ = 0.8.",
        "",
        table(rows),
        "" if done else f"(partial: {len({r['scene'] for r in rows})} scenes so far)",
        *([""] + [f"Rows of {', '.join(m['scenes'])}: from the run of commit {m['commit']} ({m['date']}, `{Path(m['file']).name}`), joined with `--merge`." for m in info.get("merged", []) if m["scenes"]] if info.get("merged") else []),
        "",
    ]
    text = "\n".join(md)
    (OUT / "physics.md").write_text(text)
    return text


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--time-limit", type=float, default=10.0)
    ap.add_argument("--scenes", nargs="*", default=None)
    ap.add_argument("--out", type=Path, default=None, help="results directory (default bench/results)")
    ap.add_argument("--merge", type=Path, nargs="*", default=[], metavar="JSONL",
                    help="earlier runs' physics.jsonl: their scenes that this run does not plan join the table, each with its run's commit")
    args = ap.parse_args()
    global OUT
    if args.out is not None:
        OUT = args.out
    # Every shipped scene: the reaching scenes and the walking ones.
    scenes = [Path(s) for s in args.scenes] if args.scenes else (
        sorted((REPO / "examples").glob("*.toml")) + sorted((REPO / "examples" / "walking").glob("*.toml")))
    OUT.mkdir(parents=True, exist_ok=True)
    info = base_properties()
    info.update(benchmark="physics", seeds=args.seeds, mujoco=__import__("mujoco").__version__)
    rows = []
    jsonl = OUT / "physics.jsonl"
    with jsonl.open("w") as f:
        f.write(json.dumps({"run": info}) + "\n")
        for sp in scenes:
            scene = ms.Scene.load(sp)
            h = model_of(scene)
            sim = Sim(h, scene)
            for seed in range(args.seeds):
                row = run_plan(sp, h, scene, sim, seed, args.time_limit)
                rows.append(row)
                f.write(json.dumps(row, default=float) + "\n")
                f.flush()
                print(sp.name, seed, row["status"], {k: row[k] for k in ("slowdown", "own_fell", "slowed_fell", "slowed_hand_error_end") if k in row}, flush=True)
            write_md(rows, args, info, done=False)
    merged = []
    for path in args.merge:
        lines = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
        run = next((x["run"] for x in lines if "run" in x), {})
        planned = {r["scene"] for r in rows}
        kept = [dict(r, run_commit=(run.get("git_commit") or "")[:7]) for r in lines if "scene" in r and r["scene"] not in planned]
        merged.append((path, run, sorted({r["scene"] for r in kept})))
        rows.extend(kept)
    info["merged"] = [{"file": str(p), "commit": (r.get("git_commit") or "")[:7], "date": r.get("date"), "scenes": sc} for p, r, sc in merged]
    print(write_md(rows, args, info, done=True))


if __name__ == "__main__":
    main()
