"""The live 3-D viewer, a viser app (viser's web client ships inside its wheel: nothing is
fetched from the network).

The scene graph: ``/floor`` (grid), ``/scene/<obstacle>``, ``/scene/target``,
``/body/<link>`` (one frame per body of the merged tree, posed every frame, with its
collision shapes as child meshes), ``/traces/<end-effector frame>``, ``/com`` (the COM's
ground projection) and ``/support`` (the support polygon), and the hooks for planners:
``/trees/<name>`` (:meth:`Viewer.add_tree`: RRT trees as line segments) and
``/attractors/<name>`` (:meth:`Viewer.add_attractors`).

The GUI: a playback folder (play/pause, the ``time`` slider, speed), the current mode and
time, the skill list with the current skill highlighted, and toggles for each overlay.
"""

from __future__ import annotations

import threading
import time as _time
from typing import Dict, Optional

import numpy as np

from ._data import BODY_RGB, COM_RGB, GHOST_RGB, HELD_RGB, OBSTACLE_RGB, SUPPORT_RGB, TARGET_RGB, TRACE_RGB, prepare

__all__ = ["Viewer"]

_FPS = 30.0


def _wxyz(R: np.ndarray) -> np.ndarray:
    from ..export.gltf import matrix_to_quat_xyzw

    x, y, z, w = matrix_to_quat_xyzw(R)
    return np.array([w, x, y, z])


class Viewer:
    """A viser server showing humanoid ``h`` in ``scene``, replaying ``trajectory``.

    ``url`` is the address to open (``port``: None takes a free one). Playback: :meth:`play`, :meth:`pause`, :meth:`set_time`
    (the ``time`` slider follows). Planner hooks: :meth:`add_tree`, :meth:`add_attractors`.
    :meth:`close` stops the server (also on leaving a ``with`` block).
    """

    def __init__(self, h, scene=None, trajectory=None, *, host: str = "127.0.0.1", port: Optional[int] = None, title: Optional[str] = None) -> None:
        from ..errors import InvalidArgumentError
        from . import _need

        if port is not None and (isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535):
            raise InvalidArgumentError(f"port: expected None (a free port) or an integer in [0, 65535], got {port!r}")
        viser = _need("viser")
        self.h = h
        self._m = prepare(h, scene, trajectory, segments=16)
        m = self._m
        self.trajectory = m.trajectory
        self.scene = m.scene
        self._lock = threading.RLock()
        self._closed = threading.Event()
        self._playing = False
        # Port 0: the system assigns a free one, so two viewers (or a busy 8080) never clash.
        self.server = viser.ViserServer(host=host, port=0 if port is None else port, verbose=False)
        s = self.server
        s.gui.configure_theme(control_width="medium", show_logo=False)
        sc = s.scene
        sc.set_up_direction("+z")
        sc.add_grid("/floor", width=6.0, height=6.0, plane="xy", cell_size=0.25, section_size=1.0)
        lo, hi = m.bounds()
        centre = 0.5 * (lo + hi)
        radius = float(np.max(hi - lo))

        @s.on_client_connect
        def _(client) -> None:  # a view from the front-right, the whole motion in frame
            client.camera.position = tuple(centre + radius * np.array([0.95, -1.2, 0.55]))
            client.camera.look_at = tuple(centre)
            client.camera.up_direction = (0.0, 0.0, 1.0)

        for o in m.obstacles:
            sc.add_mesh_simple(f"/scene/{o.name}", o.vertices, o.faces, color=OBSTACLE_RGB, flat_shading=True)
        if m.target is not None:
            sc.add_icosphere("/scene/target", radius=max(m.tolerance, 0.02), color=TARGET_RGB, position=tuple(m.target))
        # A relocation's held object moves with the palm: a node placed per frame.
        self._held = None
        if m.held is not None:
            frame, mesh = m.held
            self._held = sc.add_frame(f"/held/{mesh.name}", show_axes=False)
            sc.add_mesh_simple(f"/held/{mesh.name}/mesh", mesh.vertices, mesh.faces, color=HELD_RGB)

        self._body_nodes = []
        for k, b in enumerate(m.bodies):
            node = sc.add_frame(f"/body/{b}", show_axes=False)
            for i, mesh in enumerate(m.meshes.get(b, [])):
                sc.add_mesh_simple(f"/body/{b}/shape{i}", mesh.vertices, mesh.faces, color=BODY_RGB)
            self._body_nodes.append(node)

        # Overlays. End-effector traces over the whole motion (Fig. 10).
        self._traces = []
        if len(m.times) > 1:
            for f, path in m.ee_paths.items():
                segs = np.stack([path[:-1], path[1:]], axis=1)
                self._traces.append(sc.add_line_segments(f"/traces/{f}", segs, colors=TRACE_RGB[f], thickness=3.0, thickness_units="screen"))
        self._com = sc.add_icosphere("/com", radius=0.015, color=COM_RGB)
        self._support = None
        # Other motions of the same body played beside the main one (the simulated motion of
        # a plan): name -> (times, Q, body nodes).
        self._ghosts: Dict[str, tuple] = {}
        self._trees: Dict[str, object] = {}
        self._attractors: Dict[str, object] = {}

        # GUI.
        gui = s.gui
        gui.add_markdown(f"**{title or h.name}**" + (f" — {m.scene.name}" if getattr(m.scene, "name", None) else ""))
        with gui.add_folder("Playback"):
            self._play = gui.add_button("Play", icon=None)
            t0, t1 = float(m.times[0]), float(m.times[-1])
            step = 1.0 / _FPS if t1 > t0 else 1.0
            self._slider = gui.add_slider("time", min=t0, max=max(t1, t0 + 1e-6), step=step, initial_value=t0, disabled=t1 <= t0)
            self._speed = gui.add_slider("speed", min=0.1, max=4.0, step=0.1, initial_value=1.0)
            self._loop = gui.add_checkbox("loop", False)
        self._status = gui.add_markdown("")
        self._note = None
        with gui.add_folder("Skills"):
            self._skills_md = gui.add_markdown("")
        with gui.add_folder("Show"):
            self._show_traces = gui.add_checkbox("joint traces", True, disabled=not self._traces)
            self._show_support = gui.add_checkbox("COM and support polygon", True)
            self._show_trees = gui.add_checkbox("RRT trees", True, disabled=True)
            self._show_attractors = gui.add_checkbox("attractors", True, disabled=True)

        self._slider.on_update(lambda _e: self._render(self._slider.value))
        self._play.on_click(lambda _e: self.pause() if self._playing else self.play())

        def toggle(handles_of, cb):
            cb.on_update(lambda _e: [setattr(x, "visible", cb.value) for x in handles_of()])

        toggle(lambda: self._traces, self._show_traces)
        toggle(lambda: [x for x in (self._com, self._support) if x is not None], self._show_support)
        toggle(lambda: list(self._trees.values()), self._show_trees)
        toggle(lambda: list(self._attractors.values()), self._show_attractors)

        self._current_skill: Optional[int] = -2
        self._render(t0)
        self._thread = threading.Thread(target=self._run, name="multiskill-viewer-playback", daemon=True)
        self._thread.start()

    # --- public API ----------------------------------------------------------------------

    @property
    def port(self) -> int:
        return self.server.get_port()

    @property
    def url(self) -> str:
        host = self.server.get_host()
        if host in ("0.0.0.0", "::", ""):
            host = "localhost"
        return f"http://{host}:{self.port}"

    @property
    def time(self) -> float:
        return float(self._slider.value)

    def set_time(self, t: float) -> None:
        """Shows the motion at time ``t`` (clamped to the trajectory's span)."""
        t = float(np.clip(t, self._slider.min, self._slider.max))
        if self._slider.value == t:
            self._render(t)
        else:
            self._slider.value = t  # calls _render through the slider's callback

    def play(self) -> None:
        with self._lock:
            if self.time >= float(self._m.times[-1]) - 1e-9:
                self.set_time(float(self._m.times[0]))
            self._playing = True
            self._play.label = "Pause"

    def pause(self) -> None:
        with self._lock:
            self._playing = False
            self._play.label = "Play"

    def add_tree(self, name: str, nodes, edges, color=(90, 90, 90)):
        """Shows a search tree (the planners' RRTs, Fig. 8d): ``nodes`` (n, 3) world points
        (e.g. a hand's position at each tree node), ``edges`` (m, 2) index pairs. Returns the
        viser handle; the "RRT trees" toggle shows and hides all trees."""
        nodes = np.asarray(nodes, dtype=float).reshape(-1, 3)
        edges = np.asarray(edges, dtype=int).reshape(-1, 2)
        segs = nodes[edges] if len(edges) else np.zeros((0, 2, 3))
        hnd = self.server.scene.add_line_segments(f"/trees/{name}", segs, colors=tuple(color), thickness=1.5, thickness_units="screen")
        self._trees[name] = hnd
        self._show_trees.disabled = False
        hnd.visible = self._show_trees.value
        return hnd

    def add_ghost(self, name: str, times, Q, color=GHOST_RGB, opacity: float = 0.55):
        """Plays a second motion of the same humanoid beside the main one, translucent:
        configurations ``Q`` (n, nq) at ``times`` (n,) on the viewer's clock, each shown from
        its time until the next (the last one held). For the simulated motion of a plan
        (``ms.simulate(plan).show(plan)``): where physics took the body that the plan moved."""
        from ..errors import InvalidArgumentError

        times = np.asarray(times, dtype=float)
        Q = np.asarray(Q, dtype=float)
        if Q.ndim != 2 or Q.shape[1] != self.h.nq or len(times) != len(Q) or len(Q) == 0:
            raise InvalidArgumentError(f"ghost: expected times (n,) and Q (n, {self.h.nq}) with n >= 1, got {times.shape} and {Q.shape}")
        if not (np.all(np.isfinite(times)) and np.all(np.diff(times) >= 0)):
            raise InvalidArgumentError("ghost: times must be finite and non-decreasing")
        sc = self.server.scene
        with self._lock:
            nodes = []
            for b in self._m.bodies:
                node = sc.add_frame(f"/ghost/{name}/{b}", show_axes=False)
                for i, mesh in enumerate(self._m.meshes.get(b, [])):
                    sc.add_mesh_simple(f"/ghost/{name}/{b}/shape{i}", mesh.vertices, mesh.faces, color=color, opacity=opacity)
                nodes.append(node)
            self._ghosts[name] = (times, Q, nodes)
        self._render(self._slider.value)

    def add_attractors(self, name: str, points, color=(250, 180, 0), radius: float = 0.02):
        """Shows attractor points (Fig. 14), (n, 3) world positions. Returns the handle."""
        pts = np.asarray(points, dtype=float).reshape(-1, 3)
        hnd = self.server.scene.add_point_cloud(f"/attractors/{name}", pts, colors=tuple(color), point_size=2 * radius, point_shape="circle")
        self._attractors[name] = hnd
        self._show_attractors.disabled = False
        hnd.visible = self._show_attractors.value
        return hnd

    def set_note(self, text: str) -> None:
        """A line of text under the title (e.g. which remembered task guided the plan)."""
        if self._note is None:
            self._note = self.server.gui.add_markdown(text)
        else:
            self._note.content = text

    def wait(self) -> None:
        """Blocks until :meth:`close` (or Ctrl-C)."""
        try:
            while not self._closed.wait(0.5):
                pass
        except KeyboardInterrupt:
            pass
        finally:
            self.close()

    def close(self) -> None:
        """Stops the server (once; later calls do nothing)."""
        if not self._closed.is_set():
            self._closed.set()
            self.server.stop()

    #: viser's name for it.
    stop = close

    @property
    def closed(self) -> bool:
        """Whether the server has been stopped."""
        return self._closed.is_set()

    def __enter__(self) -> "Viewer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # --- internals -----------------------------------------------------------------------

    def _run(self) -> None:
        last = _time.monotonic()
        while not self._closed.wait(1.0 / _FPS):
            now = _time.monotonic()
            dt, last = now - last, now
            with self._lock:
                if not self._playing:
                    continue
                t = self.time + dt * float(self._speed.value)
                end = float(self._m.times[-1])
                if t >= end:
                    if self._loop.value:
                        t = float(self._m.times[0])
                    else:
                        t = end
                        self.pause()
                try:
                    self.set_time(t)
                except Exception:  # the server went away under us
                    return

    def _render(self, t: float) -> None:
        m, h = self._m, self.h
        with self._lock:
            q = self.trajectory.at(float(t))
            P = h.fk_batch(q[None], frames=m.bodies)[0]
            held = None if self._held is None else np.asarray(h.fk(q)[m.held[0]], dtype=float)
            ghosts = []
            for times, Q, nodes in self._ghosts.values():
                k = int(np.clip(np.searchsorted(times, float(t), side="right") - 1, 0, len(Q) - 1))
                ghosts.append((nodes, h.fk_batch(Q[k][None], frames=m.bodies)[0]))
            mode = h.mode(q)
            com = h.com(q)
            poly, margin = m.scene.support_polygon(h, q)
            poly = np.asarray(poly)
            with self.server.atomic():
                for node, T in zip(self._body_nodes, P):
                    node.position = tuple(T[:3, 3])
                    node.wxyz = tuple(_wxyz(T[:3, :3]))
                if held is not None:
                    self._held.position = tuple(held[:3, 3])
                    self._held.wxyz = tuple(_wxyz(held[:3, :3]))
                for nodes, GP in ghosts:
                    for node, T in zip(nodes, GP):
                        node.position = tuple(T[:3, 3])
                        node.wxyz = tuple(_wxyz(T[:3, :3]))
                self._com.position = (float(com[0]), float(com[1]), 0.002)
                if len(poly) >= 2:
                    loop = np.vstack([poly, poly[:1]])
                    pts = np.column_stack([loop, np.full(len(loop), 0.002)])
                    segs = np.stack([pts[:-1], pts[1:]], axis=1)
                    self._support = self.server.scene.add_line_segments("/support", segs, colors=SUPPORT_RGB, thickness=4.0, thickness_units="screen", visible=self._show_support.value)
                inside = "inside" if margin >= 0 else "outside"
                self._status.content = f"t = {t:.2f} s &nbsp; mode `{mode}`  \nCOM {abs(margin) * 1000:.0f} mm {inside} the support polygon"
                k = self.trajectory.skill_at(t)
                if k != self._current_skill:
                    self._current_skill = k
                    self._skills_md.content = self._skills_markdown(k)

    def _skills_markdown(self, current: Optional[int]) -> str:
        sk = self.trajectory.skills
        if not sk:
            return "_no skills_"
        lines = []
        for i, s in enumerate(sk):
            modes = ""
            if s.get("mode_before") or s.get("mode_after"):
                modes = f" `{s.get('mode_before') or '?'}` → `{s.get('mode_after') or '?'}`"
            text = f"{s['skill']} ({s['start_time']:.2f}–{s['start_time'] + s['duration']:.2f} s){modes}"
            lines.append(f"- **▶ {text}**" if i == current else f"- {text}")
        return "\n".join(lines)
