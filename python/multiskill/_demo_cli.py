"""``multiskill demo ...``: segment a demonstration by constraint type (docs/imitation.md).

    multiskill demo segment DEMO --out segments.json [--calibration C] [--markers A B C]
                                 [--joint J] [--quaternion auto|wxyz|xyzw] [--rate HZ] [--json]
    multiskill demo show DEMO [--calibration C] [...] [--png OUT.png] [--host H] [--port P]
        serves the viewer (the path coloured by segment type, lines, planes, axes, the segment
        ends as gray spheres: Fig. 16); --png draws the same picture into a file instead
"""

from __future__ import annotations

import argparse
import json
from typing import Any

__all__ = ["add_demo", "run_demo"]


def _add_input(p: argparse.ArgumentParser) -> None:
    p.add_argument("demo", metavar="DEMO", help="a demonstration: .csv, .bvh, .c3d or Qualisys .tsv")
    p.add_argument("--calibration", metavar="C", help="a calibration JSON (or a segments file's); default: the shipped one")
    p.add_argument("--markers", nargs=3, metavar="M", help="C3D / TSV: three markers on the rigid body")
    p.add_argument("--joint", help="BVH: the joint whose world pose is the demonstration")
    p.add_argument("--quaternion", choices=("auto", "wxyz", "xyzw"), default="auto", help="CSV quaternion order")
    p.add_argument("--rate", type=float, default=60.0, metavar="HZ", help="resampling rate (default 60)")


def add_demo(p: argparse.ArgumentParser) -> None:
    sub = p.add_subparsers(dest="demo_command", metavar="SUBCOMMAND", required=True)
    seg = sub.add_parser("segment", help="segment a demonstration and write the segments JSON")
    _add_input(seg)
    seg.add_argument("--out", metavar="segments.json", help="write the segments here")
    seg.add_argument("--json", action="store_true", help="print the segments JSON to standard output")
    show = sub.add_parser("show", help="draw the path, its segments coloured by type, axes, lines, planes, attractors")
    _add_input(show)
    show.add_argument("--png", metavar="OUT.png", help="draw the picture into this file instead of serving the viewer")
    show.add_argument("--host", default="127.0.0.1", help="the address to serve on (default 127.0.0.1)")
    show.add_argument("--port", type=int, default=None, help="the port (default: a free one, printed)")


def _segment(args: argparse.Namespace):
    from .imitation import Calibration, Demonstration, segment

    demo = Demonstration.load(args.demo, quaternion=args.quaternion, markers=args.markers, joint=args.joint, rate_hz=args.rate)
    cal = Calibration.load(args.calibration) if args.calibration else None
    return demo, segment(demo, cal)


def run_demo(args: argparse.Namespace) -> int:
    demo, seg = _segment(args)
    if args.demo_command == "segment":
        if args.out:
            seg.save(args.out)
        if args.json:
            print(json.dumps(seg.to_json()))
        else:
            for s in seg.segments:
                geo: Any = ""
                for k, g in s.geometry.items():
                    d = g.get("direction", g.get("normal"))
                    geo = f"{k} {'normal' if 'normal' in g else 'direction'} [{d[0]:+.2f} {d[1]:+.2f} {d[2]:+.2f}]"
                    if "angle_rad" in g:
                        geo += f", {abs(g['angle_rad']) * 57.29578:.0f}°"
                print(f"{s.t0:7.2f} {s.t1:7.2f}  {s.type:<18} {geo}")
            shares = ", ".join(f"{k} {v:.0%}" for k, v in sorted(seg.shares().items(), key=lambda kv: -kv[1]))
            print(f"{len(seg.segments)} segments over {demo.duration:.2f} s ({shares}; time scale {seg.time_scale:.2f})" + (f"; wrote {args.out}" if args.out else ""))
        return 0
    from .viewer.demo import DemoViewer, render_segmentation

    if args.png:
        render_segmentation([(demo, seg)], args.png)
        print(f"wrote {args.png}")
        return 0
    v = DemoViewer(demo, seg, host=args.host, port=args.port)
    print(f"multiskill demo viewer: {v.url}  (Ctrl-C stops it)", flush=True)
    v.wait()
    return 0
