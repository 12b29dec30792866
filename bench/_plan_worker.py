"""A planning worker for comparing two builds in one benchmark run (bench/planner.py
--baseline): reads one JSON request per line on stdin ({"scene", "seed", "time_limit",
"settings"}), plans it with whichever multiskill this interpreter imports, and writes one
JSON line back (status, the planner's own time, counts). Uses only the API that every build
since the first planner has (``_native._plan`` with seed, time_limit and settings).
"""

import json
import sys

import multiskill as ms
from multiskill import _native


def main() -> None:
    cache = {}
    print(json.dumps({"ready": True, "version": ms.__version__, "build": _native._build_profile(), "path": ms.__file__}), flush=True)
    for line in sys.stdin:
        req = json.loads(line)
        if req["scene"] not in cache:
            scene = ms.Scene.load(req["scene"])
            cache[req["scene"]] = (scene, scene.load_humanoid())
        scene, h = cache[req["scene"]]
        r = _native._plan(h, scene, seed=req["seed"], time_limit=req["time_limit"], settings=req["settings"] or None)
        st = r.stats
        out = {"status": r.status, "time_s": st["time_total"], "expansions": st["expansions"], "collision_checks": st["collision_checks"], "skills": [s["skill"] for s in r.skills]}
        print(json.dumps(out), flush=True)


if __name__ == "__main__":
    main()
