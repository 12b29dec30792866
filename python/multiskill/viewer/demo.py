"""A demonstration's segmentation drawn as the paper's Fig. 16 (matplotlib, the viewer extra):
the path coloured by segment type, fitted lines, plane patches and rotation axes, and each
segment's ends as gray spheres (the attractors)."""

from __future__ import annotations

from typing import Optional, Sequence, Tuple

import numpy as np

from ..errors import MissingPackageError

__all__ = ["render_segmentation", "TYPE_COLOURS"]

TYPE_COLOURS = {
    "stationary": "#444444", "rotation": "#d62728", "rotation_axis": "#ff7f0e", "translation": "#1f77b4",
    "translation_line": "#2ca02c", "translation_plane": "#9467bd", "free": "#bbbbbb",
}


def geometry_outlines(g: dict, span: float):
    """A segment's fitted geometry as polylines, ``[(kind, points (n, 3))]`` in the order line,
    axis, plane: the line and the axis as strokes through their point, the plane as a closed
    square about its point; their sizes a share of the path's span."""
    out = []
    if "line" in g:
        c, d = g["line"]["point"], g["line"]["direction"]
        out.append(("line", np.array([c - 0.6 * span * d, c + 0.6 * span * d])))
    if "axis" in g:
        c, d = g["axis"]["point"], g["axis"]["direction"]
        out.append(("axis", np.array([c - 0.3 * span * d, c + 0.3 * span * d])))
    if "plane" in g:
        c, n = g["plane"]["point"], g["plane"]["normal"]
        a = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
        a /= np.linalg.norm(a)
        b = np.cross(n, a)
        r = 0.3 * span
        out.append(("plane", np.array([c + r * (x * a + y * b) for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])))
    return out


def render_segmentation(items: Sequence[Tuple[object, object]], out: str, titles: Optional[Sequence[str]] = None) -> str:
    """Draw (Demonstration, Segmentation) pairs side by side into the PNG ``out``."""
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise MissingPackageError("drawing needs matplotlib: pip install 'multiskill[viewer]'", "matplotlib") from None
    fig = plt.figure(figsize=(4.2 * len(items), 4.4), dpi=110)
    for i, (demo, seg) in enumerate(items):
        ax = fig.add_subplot(1, len(items), i + 1, projection="3d")
        t = demo.times
        p = demo.positions
        labels = seg.labels(t)
        for kind, colour in TYPE_COLOURS.items():
            m = labels == kind
            if m.any():
                pts = np.where(m[:, None], p, np.nan)
                ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], color=colour, lw=2.2, label=kind.replace("_", " "))
        span = float(np.ptp(p, axis=0).max()) or 0.1
        # a turning hand stays in place: its x axis drawn as a fan shows the rotation
        from ..imitation._rotations import to_matrix

        xaxis = to_matrix(demo.quaternions)[:, :, 0]
        stub = 0.15 * max(span, 0.2)
        for k in range(0, len(t), 3):
            if labels[k] in ("rotation", "rotation_axis", "free"):
                e = np.array([p[k], p[k] + stub * xaxis[k]])
                ax.plot(e[:, 0], e[:, 1], e[:, 2], color=TYPE_COLOURS[labels[k]], lw=0.6, alpha=0.6)
        style = {
            "line": dict(linestyle=":", color=TYPE_COLOURS["translation_line"], lw=1),
            "axis": dict(linestyle="--", color=TYPE_COLOURS["rotation_axis"], lw=1.5),
            "plane": dict(color=TYPE_COLOURS["translation_plane"], lw=0.8, alpha=0.7),
        }
        for s in seg.segments:
            for kind, e in geometry_outlines(s.geometry, span):
                ax.plot(e[:, 0], e[:, 1], e[:, 2], **style[kind])
        ends = np.array([s.start_position for s in seg.segments] + [seg.segments[-1].end_position])
        ax.scatter(ends[:, 0], ends[:, 1], ends[:, 2], s=60, color="0.6", edgecolor="0.3", depthshade=False)
        ax.set_title(titles[i] if titles else (demo.source or "demonstration"), fontsize=9)
        ax.set_xticklabels([]); ax.set_yticklabels([]); ax.set_zticklabels([])
    from matplotlib.lines import Line2D

    fig.legend([Line2D([], [], color=c, lw=2.5) for c in TYPE_COLOURS.values()], [k.replace("_", " ") for k in TYPE_COLOURS],
               loc="lower center", ncol=len(TYPE_COLOURS), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 0.96))
    fig.savefig(out)
    plt.close(fig)
    return out


class DemoViewer:
    """A viser server showing a demonstration and its segmentation (Fig. 16): the path
    coloured by segment type (``/demo/path/<k>``), fitted lines, plane outlines and axes
    (``/demo/geometry/<k>``), the segment ends as gray spheres (``/demo/attractors/<k>``: the
    constrained attractors), and the hand's frame at the ``time`` slider (``/demo/hand``).
    ``url`` is the address; :meth:`close` stops it."""

    def __init__(self, demo, seg, *, host: str = "127.0.0.1", port: Optional[int] = None) -> None:
        from . import _need

        viser = _need("viser")
        self.demo, self.seg = demo, seg
        self.server = viser.ViserServer(host=host, port=0 if port is None else port, verbose=False)
        s = self.server
        s.gui.configure_theme(control_width="medium", show_logo=False)
        sc = s.scene
        sc.set_up_direction("+z")
        p = demo.positions
        lo, hi = p.min(axis=0), p.max(axis=0)
        centre, span = 0.5 * (lo + hi), float(np.max(hi - lo)) or 0.1

        @s.on_client_connect
        def _(client) -> None:
            client.camera.position = tuple(centre + span * np.array([1.2, -1.5, 0.9]))
            client.camera.look_at = tuple(centre)
            client.camera.up_direction = (0.0, 0.0, 1.0)

        def rgb(kind):
            h = TYPE_COLOURS[kind].lstrip("#")
            return tuple(int(h[i:i + 2], 16) for i in (0, 2, 4))

        t = demo.times
        self.path_nodes, self.geometry_nodes, self.attractor_nodes = [], [], []
        for k, s_ in enumerate(seg.segments):
            m = (t >= s_.t0 - 1e-9) & (t <= s_.t1 + 1e-9)
            pts = p[m]
            if len(pts) >= 2:
                self.path_nodes.append(sc.add_line_segments(f"/demo/path/{k}", np.stack([pts[:-1], pts[1:]], axis=1),
                                                            colors=rgb(s_.type), thickness=4.0, thickness_units="screen"))
            outlines = geometry_outlines(s_.geometry, span)
            if outlines:
                line = outlines[0][1]
                segs = np.stack([line[:-1], line[1:]], axis=1)
                self.geometry_nodes.append(sc.add_line_segments(f"/demo/geometry/{k}", segs, colors=rgb(s_.type), thickness=1.5, thickness_units="screen"))
        ends = [s_.start_position for s_ in seg.segments] + [seg.segments[-1].end_position]
        for k, e in enumerate(ends):
            self.attractor_nodes.append(sc.add_icosphere(f"/demo/attractors/{k}", radius=0.01 * max(span, 0.2), color=(150, 150, 150), position=tuple(e)))
        self.hand = sc.add_frame("/demo/hand", axes_length=0.05 * max(span, 0.5), axes_radius=0.003)
        self.slider = s.gui.add_slider("time", min=float(t[0]), max=float(t[-1]), step=1.0 / demo.rate_hz, initial_value=float(t[0]))
        self.label = s.gui.add_markdown("")
        legend = "  \n".join(f"<span style='color:{c}'>■</span> {k.replace('_', ' ')}" for k, c in TYPE_COLOURS.items())
        s.gui.add_markdown(legend)

        @self.slider.on_update
        def _(_event) -> None:
            self.set_time(self.slider.value)

        self.set_time(float(t[0]))

    @property
    def url(self) -> str:
        host = self.server.get_host()
        return f"http://{'127.0.0.1' if host in ('0.0.0.0', '') else host}:{self.server.get_port()}"

    def set_time(self, time: float) -> None:
        t = self.demo.times
        k = int(np.clip(np.searchsorted(t, time), 0, len(t) - 1))
        self.hand.position = tuple(self.demo.positions[k])
        self.hand.wxyz = tuple(self.demo.quaternions[k])
        self.label.content = f"t = {t[k]:.2f} s: **{self.seg.labels([t[k]])[0].replace('_', ' ')}**"

    def close(self) -> None:
        self.server.stop()

    def wait(self) -> None:
        try:
            while True:
                import time as _t

                _t.sleep(0.5)
        except KeyboardInterrupt:
            pass
        finally:
            self.close()
