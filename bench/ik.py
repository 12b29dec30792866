"""Limb IK per solve: multiskill's closed forms and numerical fallback (Rust) against placo's
KinematicsSolver, on the same targets and the same URDFs.

Run from the repository root with our venv active::

    python bench/ik.py            # full run, ~2-3 minutes (plus creating placo's venv once)
    python bench/ik.py --quick    # fewer targets

Steps:
1. ``cargo bench -p multiskill --bench ik`` times our solvers on targets made by FK of
   random valid limb configurations (fixed seed), every solve seeded from the standing pose,
   and writes the targets of the cases the peer also solves.
2. ``bench/_placo_peer.py`` runs placo on those targets in placo's own virtual environment
   (placo pins its own Pinocchio): ``--placo-python PATH``, or ``bench/.venv-placo``, created
   from PyPI if missing.
3. The peer's answers are checked against our limits (placo knows only the hinge ranges, not
   our swing–twist ball limits).

Both solvers run on one CPU alone (``--cpu N``; by default the last this process may use,
``--cpu -1`` not pinned), and both make ``--passes`` (3) passes over each case's targets, a
target's time being its fastest pass (ours: each pass times 16 repetitions; placo's: a whole
solve loop). On the shared 2-core machine here, unpinned single-pass medians moved by up to
15 % between runs, and a pinned single pass still met bursts of load that slowed a whole
case by 30-50 %; the fastest of three passes is not moved by one.

Writes one JSON line per case to ``bench/results/ik.jsonl`` (appended: a log, each line
carrying the run's machine and build properties) and the table to ``bench/results/ik.md``
(overwritten: what bench/README.md quotes).

Fairness, as far as it goes: both start every target from the standing configuration and
may move only the limb's joints within their hinge limits. Ours is exact (an answer counts
when FK of it is within 1e-9 m and 1e-9 rad, in practice ~1e-14; the numerical solver stops
at 1e-10); placo is iterated until within 1e-6 m and 1e-6 rad (at most 200 iterations).
The peer's time is that of its converged solves, counting only the time inside
``solve(True)`` and ``update_kinematics()`` (the loop with our error check in numpy is also
recorded); ours is the median over the targets it solved. Ours runs in Rust, the peer's C++
is driven from Python, one call per iteration, as placo is meant to be used.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path
from typing import Dict, List, Optional

from _runinfo import base_properties, run

REPO = Path(__file__).resolve().parent.parent
RESULTS = REPO / "bench" / "results"
PLACO_VENV = REPO / "bench" / ".venv-placo"
PEER = REPO / "bench" / "_placo_peer.py"
SEED = 1
#: The issue's targets for the analytic 7-DOF arm.
TARGET_US = 2.0
TARGET_RATIO = 100.0


# --- run properties --------------------------------------------------------------------------


def run_properties(quick: bool) -> Dict[str, object]:
    """Taken at the start of the run; the peer's versions are added when it has run."""
    return {
        **base_properties(),
        "rustc": run("rustc", "--version"),
        "rust_bench_build": "cargo bench (profile bench = release, thin LTO)",
        "quick": quick,
        "seed": SEED,
    }


# --- the peer's environment ------------------------------------------------------------------


def placo_python(explicit: Optional[str]) -> Path:
    """A Python with placo: the one given, or bench/.venv-placo (created if missing)."""
    if explicit:
        return Path(explicit)
    py = PLACO_VENV / "bin" / "python"
    if py.exists() and _imports_placo(py):
        return py
    print(f"creating {PLACO_VENV.relative_to(REPO)} (pip install placo) ...", file=sys.stderr)
    t = time.time()
    subprocess.run([sys.executable, "-m", "venv", str(PLACO_VENV)], check=True)
    pip = [str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check"]
    subprocess.run([*pip, "placo"], check=True)
    if not _imports_placo(py):
        # placo's Pinocchio may want a newer tinyxml2 than its wheel pins (MODELS.md).
        subprocess.run([*pip, "cmeel-tinyxml2==11.0.0"], check=True)
        if not _imports_placo(py):
            err = subprocess.run([str(py), "-c", "import pinocchio, placo"], capture_output=True, text=True).stderr
            raise SystemExit(f"error: placo does not import in {PLACO_VENV}:\n{err}")
    print(f"  done in {time.time() - t:.0f} s", file=sys.stderr)
    return py


def _imports_placo(py: Path) -> bool:
    return subprocess.run([str(py), "-c", "import pinocchio, placo"], capture_output=True).returncode == 0


# --- the two halves --------------------------------------------------------------------------


def pinned(cpu: Optional[int]):
    """A preexec_fn running the child on `cpu` alone (None: wherever the scheduler puts it)."""
    if cpu is None:
        return None
    return lambda: os.sched_setaffinity(0, {cpu})


def run_ours(site_packages: Path, targets_out: Path, quick: bool, n: Optional[int], exe: Optional[str],
             cpu: Optional[int], passes: int) -> List[Dict[str, object]]:
    if not exe:
        # Built first, on every core; then run where the peer will run.
        subprocess.run(["cargo", "bench", "-q", "-p", "multiskill", "--bench", "ik", "--no-run"], cwd=REPO, check=True)
    cmd = [exe] if exe else ["cargo", "bench", "-q", "-p", "multiskill", "--bench", "ik", "--"]
    cmd += ["--site-packages", str(site_packages), "--targets-out", str(targets_out), "--seed", str(SEED),
            "--passes", str(passes)]
    if quick:
        cmd.append("--quick")
    if n is not None:
        cmd += ["--n", str(n)]
    print("$ " + " ".join(cmd), file=sys.stderr)
    out = subprocess.run(cmd, cwd=REPO, stdout=subprocess.PIPE, text=True, check=True, preexec_fn=pinned(cpu)).stdout
    return [json.loads(line) for line in out.splitlines() if line.startswith("{")]


def run_peer(py: Path, targets: Path, out: Path, cpu: Optional[int], passes: int) -> Dict[str, object]:
    cmd = [str(py), str(PEER), str(targets), str(out), "--passes", str(passes)]
    print("$ " + " ".join(cmd), file=sys.stderr)
    subprocess.run(cmd, cwd=REPO, check=True, preexec_fn=pinned(cpu))
    return json.loads(out.read_text())


def check_peer_limits(case: Dict[str, object], peer: Dict[str, object]) -> int:
    """How many of the peer's converged answers satisfy all our limits (hinges and balls)."""
    import multiskill as ms

    h = ms.Humanoid.from_files(case["urdf"], case["limbs"])
    scene = ms.Scene.empty()
    only_limits = {k: False for k, v in ms.Scene.default_options().items() if isinstance(v, bool)}
    only_limits["joint_limits"] = True
    names = list(h.joint_names)
    idx = [7 + names.index(j) for j in case["joints"]]
    q0 = h.standing()
    ok = 0
    for conv, vals in zip(peer["converged"], peer["q"]):
        if not conv:
            continue
        q = q0.copy()
        q[idx] = vals
        ok += bool(scene.check(h, q, options=only_limits))
    return ok


# --- the table -------------------------------------------------------------------------------


def _us(ns: Optional[float]) -> str:
    if ns is None or ns != ns:
        return "—"
    us = ns / 1000.0
    return f"{us:.2f}" if us < 10 else f"{us:.1f}" if us < 100 else f"{us:.0f}"


def _pct(k: int, n: int) -> str:
    return f"{100.0 * k / n:.1f} % ({k}/{n})"


CASE_LABEL = {
    "search": "ψ search (0, ±0.05…)",
    "intervals": "ψ intervals",
    "fixed0": "ψ fixed = 0",
    "fixed_true": "ψ fixed = true ψ",
}


def label(r: Dict[str, object]) -> str:
    model, limb, kind = r["model"], r["limb"].replace("_", " "), r["ik"]
    tag = r["case"].split(".")[-1]
    what = {"arm7": "7-DOF arm", "leg7": "7-DOF leg", "leg6": "6-DOF leg", "arm5": "5-DOF arm", "numeric": "numerical"}[kind]
    extra = CASE_LABEL.get(tag, "")
    return f"{model} {limb}, {what}" + (f", {extra}" if extra else "")


def table(rows: List[Dict[str, object]]) -> str:
    head = ("| case | ours median µs | ours success | peer (placo) median µs | peer success | ratio |\n"
            "|---|---:|---:|---:|---:|---:|")
    lines = [head]
    for r in rows:
        n = r["targets"]
        peer = r.get("peer")
        if peer:
            pm = _us(peer["median_solver_ns"])
            ps = _pct(peer["converged"], peer["targets"])
            ratio = peer["median_solver_ns"] / r["median_ns_success"] if r["success"] else float("nan")
            rs = f"{ratio:.0f}×" if ratio >= 10 else f"{ratio:.1f}×"
        else:
            pm = ps = rs = "—"
        extra = ""
        if r["ik"] == "numeric":
            extra = f" · {r['median_iterations']:.0f} it."
            if peer:
                pm += f" · {peer['median_iterations']:.0f} it."
        lines.append(f"| {label(r)} | {_us(r['median_ns_success'])}{extra} | {_pct(r['success'], n)} | {pm} | {ps} | {rs} |")
    return "\n".join(lines)


def notes(rows: List[Dict[str, object]], props: Dict[str, object]) -> str:
    out = []
    for r in rows:
        if r["ik"] == "arm7" and r["case"].endswith((".search", ".intervals")):
            us = r["median_ns_success"] / 1000.0
            verdict = "meets" if us <= TARGET_US else f"misses by {us / TARGET_US:.1f}×"
            line = f"- {label(r)}: {us:.2f} µs against the issue's ≤ {TARGET_US:.0f} µs: {verdict}"
            if r.get("peer"):
                ratio = r["peer"]["median_solver_ns"] / r["median_ns_success"]
                line += (f"; placo takes {ratio:.1f}× our time, against the issue's ≥ {TARGET_RATIO:.0f}×: "
                         f"{'meets' if ratio >= TARGET_RATIO else 'misses'}")
            if "median_orbit_tries" in r:
                fixed = next((x for x in rows if x["case"] == r["case"].rsplit(".", 1)[0] + ".fixed_true"), None)
                line += f" (the search evaluated a median {r['median_orbit_tries']:.0f} ψ, mean {r['mean_orbit_tries']:.1f}"
                if fixed:
                    line += f"; one evaluation at a feasible ψ costs {fixed['median_ns_success'] / 1000:.2f} µs"
                line += ")"
            out.append(line + ".")
    for r in rows:
        if r.get("both_solved"):
            ratio = r["peer"]["median_solver_ns_both_solved"] / r["median_ns_both_solved"]
            out.append(f"- {label(r)}, on the {r['both_solved']} targets both solved: ours {_us(r['median_ns_both_solved'])} µs, "
                       f"placo {_us(r['peer']['median_solver_ns_both_solved'])} µs, ratio {ratio:.1f}×.")
    seen = set()
    for r in rows:
        p = r.get("peer")
        if not p or p["case"] in seen:
            continue
        seen.add(p["case"])
        out.append(
            f"- placo on {p['case']}: {p['converged']}/{p['targets']} converged (≤ 1e-6 m, 1e-6 rad, "
            f"≤ {props.get('peer_max_iterations', 200)} iterations), median {p['median_iterations']:.0f} iterations, "
            f"{_us(p['median_solver_ns'])} µs in placo's calls, {_us(p['median_total_ns'])} µs with the loop and "
            f"our convergence check; {p['within_our_limits']} of its {p['converged']} answers are also within our "
            f"ball limits; {p['exceptions']} QP failures."
        )
    return "\n".join(out)


# --- main ------------------------------------------------------------------------------------


def summarise_peer(p: Dict[str, object]) -> Dict[str, object]:
    conv = p["converged"]
    ok = [i for i, c in enumerate(conv) if c]
    med = lambda xs: statistics.median(xs) if xs else float("nan")  # noqa: E731
    return {
        "case": p["case"],
        "targets": len(conv),
        "converged": len(ok),
        "median_solver_ns": med([p["solver_ns"][i] for i in ok]),
        "median_total_ns": med([p["total_ns"][i] for i in ok]),
        "median_iterations": med([p["iterations"][i] for i in ok]),
        "mean_iterations": (sum(p["iterations"][i] for i in ok) / len(ok)) if ok else float("nan"),
        "median_ns_all_targets": med(p["total_ns"]),
        "exceptions": p["exceptions"],
        "worst_converged_error_m": max((p["error_m"][i] for i in ok), default=float("nan")),
        "worst_converged_error_rad": max((p["error_rad"][i] for i in ok), default=float("nan")),
        "model_check_error": p["model_check_error"],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="500 targets per case (100 for Talos) instead of 5000 (1000)")
    ap.add_argument("--n", type=int, help="targets per case (the numerical case takes a fifth)")
    ap.add_argument("--placo-python", help="a Python with placo installed (default: bench/.venv-placo, created if missing)")
    ap.add_argument("--site-packages", type=Path, default=Path(sysconfig.get_paths()["purelib"]),
                    help="where example-robot-data is installed (Romeo, Talos); default: this Python's")
    ap.add_argument("--no-peer", action="store_true", help="skip placo")
    ap.add_argument("--rust-bench", metavar="EXE",
                    help="a built bench executable (target/release/deps/ik-*) to run instead of cargo bench")
    ap.add_argument("--out", type=Path, default=RESULTS)
    ap.add_argument("--cpu", type=int,
                    help="run both solvers on this CPU alone (default: the last this process may use; -1: no pinning). "
                         "On a shared machine a pinned process is far steadier, and both run the same way")
    ap.add_argument("--passes", type=int, default=3,
                    help="passes over each case's targets, for both solvers; a target's time is its fastest pass")
    args = ap.parse_args()
    args.passes = max(1, args.passes)

    t0 = time.time()
    props = run_properties(args.quick)
    cpu: Optional[int] = args.cpu
    if cpu is None and hasattr(os, "sched_getaffinity"):
        cpu = max(os.sched_getaffinity(0))
    if cpu is not None and (cpu < 0 or not hasattr(os, "sched_setaffinity")):
        cpu = None
    props["pinned_cpu"] = cpu
    props["passes"] = args.passes
    py = None if args.no_peer else placo_python(args.placo_python)
    with tempfile.TemporaryDirectory() as tmp:
        targets = Path(tmp) / "targets.json"
        rows = run_ours(args.site_packages, targets, args.quick, args.n, args.rust_bench, cpu, args.passes)
        load_mid = os.getloadavg()[0]
        peer_raw: Dict[str, object] = {"meta": {}, "cases": []}
        if py is not None:
            peer_raw = run_peer(py, targets, Path(tmp) / "peer.json", cpu, args.passes)
        cases = {c["case"]: c for c in json.loads(targets.read_text())["cases"]}
    meta = peer_raw["meta"]
    props.update(placo=meta.get("placo"), placo_pinocchio=meta.get("pinocchio"), placo_python=meta.get("python"))
    if args.rust_bench:
        src = rows[0].get("source_dir") if rows else None
        props["rust_bench_build"] = f"prebuilt bench executable built from {src} (not from this tree)"
    props["load_avg_1min_after_ours"] = load_mid
    props["peer_max_iterations"] = peer_raw["meta"].get("max_iterations")
    peers = {}
    peer_conv = {p["case"]: p["converged"] for p in peer_raw["cases"]}
    peer_solver_ns = {p["case"]: p["solver_ns"] for p in peer_raw["cases"]}
    for p in peer_raw["cases"]:
        s = summarise_peer(p)
        s["within_our_limits"] = check_peer_limits(cases[p["case"]], p)
        peers[p["case"]] = s
    for r in rows:
        base = ".".join(r["case"].split(".")[:3])
        key = base if base in peers else r["case"] if r["case"] in peers else None
        if key is None:
            continue
        r["peer"] = dict(peers[key])
        # Both on the same targets: those both solved.
        mine = cases[key]["ours"][r["case"]]
        conv = peer_conv[key]
        both = [i for i, (a, b) in enumerate(zip(mine["success"], conv)) if a and b]
        r["both_solved"] = len(both)
        r["median_ns_both_solved"] = statistics.median([mine["ns"][i] for i in both]) if both else float("nan")
        r["peer"]["median_solver_ns_both_solved"] = (
            statistics.median([peer_solver_ns[key][i] for i in both]) if both else float("nan"))
    props["load_avg_1min_end"] = os.getloadavg()[0]
    props["wall_s"] = round(time.time() - t0, 1)

    args.out.mkdir(parents=True, exist_ok=True)
    with open(args.out / "ik.jsonl", "a") as f:
        for r in rows:
            f.write(json.dumps({**r, "run": props}, default=float) + "\n")
    md = "\n\n".join([
        "# Limb IK: time per solve",
        f"Written by `python bench/ik.py{' --quick' if args.quick else ''}` on {props['date']} "
        f"(commit {str(props['git_commit'])[:10]}{'+dirty' if props['git_dirty'] else ''}); {props['cpu']}, "
        f"{props['cores']} cores (load {props['load_avg_1min_start']:.1f} at start, {props['load_avg_1min_end']:.1f} at end; "
        f"{'both solvers on CPU %d alone' % cpu if cpu is not None else 'not pinned'}; "
        f"each target's time the fastest of {args.passes} passes, for both); "
        f"{props['rustc']}, {props['rust_bench_build']}; peer placo {props['placo'] or '—'} (Pinocchio {props['placo_pinocchio'] or '—'}, "
        f"Python {props['placo_python'] or '—'}).",
        "Targets: FK of random valid limb configurations (uniform in the hinge ranges, accepted by the ball "
        f"limits; seed {SEED}); every solve starts from the standing pose. Ours: median µs over the targets "
        "solved, an answer counting when FK of it is within 1e-9 m / 1e-9 rad of the target (in practice "
        "~1e-14; the numerical solver converges to 1e-10) and inside every limit (hinges and swing–twist balls). "
        "Peer: placo's KinematicsSolver (frame task on the limb's end link, every other joint and the "
        "floating base masked, joint limits on), `solve(True)` + `update_kinematics()` repeated until within "
        "1e-6 m and 1e-6 rad, at most 200 iterations; median over its converged solves of the time inside "
        "those two calls (driven from Python). Ratio = peer median / ours median.",
        table(rows),
        notes(rows, props),
    ])
    (args.out / "ik.md").write_text(md + "\n")
    print()
    print(table(rows))
    print()
    print(notes(rows, props))
    print(f"\nwrote {args.out / 'ik.jsonl'} (appended) and {args.out / 'ik.md'}; {props['wall_s']} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
