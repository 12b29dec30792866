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
        for s in seg.segments:
            g = s.geometry
            if "line" in g:
                c, d = g["line"]["point"], g["line"]["direction"]
                e = np.array([c - 0.6 * span * d, c + 0.6 * span * d])
                ax.plot(e[:, 0], e[:, 1], e[:, 2], ":", color=TYPE_COLOURS["translation_line"], lw=1)
            if "axis" in g:
                c, d = g["axis"]["point"], g["axis"]["direction"]
                e = np.array([c - 0.3 * span * d, c + 0.3 * span * d])
                ax.plot(e[:, 0], e[:, 1], e[:, 2], "--", color=TYPE_COLOURS["rotation_axis"], lw=1.5)
            if "plane" in g:
                c, n = g["plane"]["point"], g["plane"]["normal"]
                a = np.cross(n, [1.0, 0, 0] if abs(n[0]) < 0.9 else [0, 1.0, 0])
                a /= np.linalg.norm(a)
                b = np.cross(n, a)
                r = 0.3 * span
                quad = np.array([c + r * (x * a + y * b) for x, y in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])
                ax.plot(quad[:, 0], quad[:, 1], quad[:, 2], color=TYPE_COLOURS["translation_plane"], lw=0.8, alpha=0.7)
        ends = np.array([s.start_position for s in seg.segments] + [seg.segments[-1].end_position])
        ax.scatter(ends[:, 0], ends[:, 1], ends[:, 2], s=60, color="0.6", edgecolor="0.3", depthshade=False)
        ax.set_title(titles[i] if titles else (demo.source or "demonstration"), fontsize=9)
        ax.set_xticklabels([]); ax.set_yticklabels([]); ax.set_zticklabels([])
        if i == 0:
            ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out
