"""A film strip of key postures (matplotlib, no display needed): one 3-D panel per key time,
side by side, all with the same view and scale, like the paper's figures. Each panel shows
the body (its collision capsules and hulls, shaded), the obstacles, the task target, the
end-effector traces over the whole motion (Fig. 10), and the support polygon with the COM's
ground projection (Fig. 6).
"""

from __future__ import annotations

import os
from typing import Optional, Sequence, Tuple, Union

import numpy as np

from ._data import BODY_RGB, COM_RGB, HELD_RGB, OBSTACLE_RGB, SUPPORT_RGB, TARGET_RGB, TRACE_RGB, key_times, prepare

__all__ = ["film_strip", "render_png"]

PathLike = Union[str, "os.PathLike[str]"]

_LIGHT = np.array([0.35, -0.45, 0.82]) / np.linalg.norm([0.35, -0.45, 0.82])


def _shade(tris: np.ndarray, rgb: Tuple[int, int, int], alpha: float = 1.0) -> np.ndarray:
    n = np.cross(tris[:, 1] - tris[:, 0], tris[:, 2] - tris[:, 0])
    ln = np.linalg.norm(n, axis=1, keepdims=True)
    n = n / np.where(ln > 0, ln, 1)
    k = 0.42 + 0.58 * np.clip(n @ _LIGHT, 0.0, 1.0)
    c = np.clip(np.outer(k, np.asarray(rgb) / 255.0), 0, 1)
    return np.column_stack([c, np.full(len(c), alpha)])


def film_strip(
    h,
    scene=None,
    trajectory=None,
    *,
    times: Optional[Sequence[float]] = None,
    frames: Optional[int] = None,
    panel_size: Tuple[int, int] = (360, 480),
    elev: float = 16.0,
    azim: float = -58.0,
    traces: bool = True,
    support: bool = True,
    title: Optional[str] = None,
):
    """A matplotlib ``Figure`` of key postures, ``panel_size`` = (width, height) pixels per
    panel at 100 dpi (the figure is ``panels * width`` by ``height`` pixels).

    Key times: ``times`` if given; else each skill's start and the end (when the trajectory
    has skills); else ``frames`` (default 5) evenly spaced. Without a trajectory, one panel of
    the scene's start posture.
    """
    from . import _need

    _need("matplotlib")
    from matplotlib.figure import Figure
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    m = prepare(h, scene, trajectory, segments=10)
    traj = m.trajectory
    ts = np.atleast_1d(np.asarray(times, dtype=float)) if times is not None else key_times(traj, frames)
    n = len(ts)
    w, hp = panel_size
    fig = Figure(figsize=(w * n / 100.0, hp / 100.0), dpi=100)
    fig.patch.set_facecolor("white")
    lo, hi = m.bounds()
    lo = np.minimum(lo, [lo[0], lo[1], 0.0])
    centre = 0.5 * (lo + hi)
    half = 0.5 * float(np.max(hi - lo)) * 1.02 + 0.05
    sk_names = m.bodies
    obst_tris = [o.vertices[o.faces] for o in m.obstacles]
    for i, t in enumerate(ts):
        ax = fig.add_subplot(1, n, i + 1, projection="3d")
        ax.computed_zorder = False
        ax.set_facecolor("white")
        # the floor: a grid of lines at z = 0
        g = np.arange(np.floor((centre[0] - half) * 4) / 4, centre[0] + half + 1e-9, 0.25)
        gy = np.arange(np.floor((centre[1] - half) * 4) / 4, centre[1] + half + 1e-9, 0.25)
        segs = [[(x, gy[0], 0), (x, gy[-1], 0)] for x in g] + [[(g[0], y, 0), (g[-1], y, 0)] for y in gy]
        ax.add_collection3d(Line3DCollection(segs, colors=(0.82, 0.82, 0.82, 1.0), linewidths=0.5, zorder=0))
        q = traj.at(t)
        P = h.fk_batch(q[None], frames=sk_names)[0]
        if support:
            poly, _ = m.scene.support_polygon(h, q)
            poly = np.asarray(poly)
            if len(poly) >= 2:
                loop = np.vstack([poly, poly[:1]])
                ax.plot(loop[:, 0], loop[:, 1], np.zeros(len(loop)), color=np.array(SUPPORT_RGB) / 255, lw=1.4, zorder=1)
            c = h.com(q)
            ax.scatter([c[0]], [c[1]], [0.0], color=np.array(COM_RGB) / 255, s=14, zorder=1, depthshade=False)
        tris, cols = [], []
        for b, meshes in m.meshes.items():
            T = P[sk_names.index(b)]
            for mesh in meshes:
                v = mesh.vertices @ T[:3, :3].T + T[:3, 3]
                tt = v[mesh.faces]
                tris.append(tt)
                cols.append(_shade(tt, BODY_RGB))
        for tt in obst_tris:
            tris.append(tt)
            cols.append(_shade(tt, OBSTACLE_RGB, 0.85))
        held = m.held_vertices(q)
        if held is not None:
            tt = held[m.held[1].faces]
            tris.append(tt)
            cols.append(_shade(tt, HELD_RGB, 0.9))
        if tris:
            allt = np.concatenate(tris)
            pc = Poly3DCollection(allt, facecolors=np.concatenate(cols), edgecolors="none", linewidths=0, zorder=2)
            ax.add_collection3d(pc)
        if traces and len(traj) > 1:
            for f, path in m.ee_paths.items():
                ax.plot(path[:, 0], path[:, 1], path[:, 2], color=np.array(TRACE_RGB[f]) / 255, lw=1.0, zorder=3)
        if m.target is not None:
            ax.scatter([m.target[0]], [m.target[1]], [m.target[2]], color=np.array(TARGET_RGB) / 255, marker="*", s=90, zorder=4, depthshade=False)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
        ax.set_zlim(max(0.0, centre[2] - half) - 0.02, max(0.0, centre[2] - half) + 2 * half)
        ax.set_box_aspect((1, 1, 1), zoom=1.25)
        ax.view_init(elev=elev, azim=azim)
        ax.set_axis_off()
        label = f"t = {t:.2f} s"
        k = traj.skill_at(t)
        if k is not None:
            label += f"  {traj.skills[k]['skill']}"
        label += f"  {h.mode(q)}"
        ax.set_title(label, fontsize=9, y=0.97)
    fig.subplots_adjust(left=0, right=1, bottom=0, top=0.96 if title is None else 0.9, wspace=0)
    if title is not None:
        fig.suptitle(title, fontsize=11)
    return fig


def render_png(path: PathLike, h, scene=None, trajectory=None, **kwargs) -> Tuple[int, int]:
    """Writes :func:`film_strip` to a PNG file; returns its (width, height) in pixels."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = film_strip(h, scene, trajectory, **kwargs)
    FigureCanvasAgg(fig)
    fig.savefig(str(path), dpi=100, facecolor="white")
    w, hh = fig.get_size_inches() * fig.dpi
    return int(round(w)), int(round(hh))
