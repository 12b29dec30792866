"""Looking at motions: a live 3-D viewer, a film strip of key postures, a self-contained
HTML replay.

    import multiskill as ms
    scene = ms.Scene.load("examples/table_reach.toml")
    h = scene.load_humanoid()
    v = ms.viewer.show(h, scene)                     # a free port; prints the URL, returns
    v.close()                                        # ... the running viewer: stop it
    ms.viewer.render_png("strip.png", h, scene, traj)  # a film strip (matplotlib)
    ms.viewer.write_html("replay.html", h, scene, traj)

The live viewer and the film strip need the ``viewer`` extra (``pip install
multiskill[viewer]``: viser, matplotlib); the HTML page needs nothing.
"""

from __future__ import annotations

from typing import Any, Optional

__all__ = ["show", "Viewer", "film_strip", "render_png", "write_html", "html_document"]


def _need(module: str):
    """Imports ``module`` (viser, matplotlib), or raises MissingPackageError naming the extra."""
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError as e:
        from ..errors import MissingPackageError

        package = module.split(".")[0]
        raise MissingPackageError(f"{package} is not installed: pip install 'multiskill[viewer]' (or pip install {package})", package=package) from e


def show(h, scene=None, trajectory=None, *, host: str = "127.0.0.1", port: Optional[int] = None, block: bool = False, title=None):
    """Serves the viewer (:class:`~multiskill.viewer.app.Viewer`) of humanoid ``h`` in
    ``scene`` replaying ``trajectory`` (either may be None), prints its URL and returns it:
    call ``.close()`` (or ``.stop()``, as on a viser server) when done, or use it in a
    ``with`` block. ``port``: None takes a free one (``.port`` and ``.url`` say which); a
    number is tried first, then the ports above it, as viser does. ``block=True`` serves
    until Ctrl-C, then stops the server (what ``multiskill view`` does)."""
    from .app import Viewer

    v = Viewer(h, scene, trajectory, host=host, port=port, title=title)
    print(f"multiskill viewer: {v.url}", flush=True)
    if block:
        v.wait()
    return v


def __getattr__(name: str) -> Any:  # the heavy modules load on first use
    if name == "Viewer":
        from .app import Viewer

        return Viewer
    if name in ("film_strip", "render_png"):
        from . import film

        return getattr(film, name)
    if name in ("write_html", "html_document"):
        from . import html

        return getattr(html, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
