"""The simulated motion as an MP4, rendered headless by MuJoCo (EGL, else OSMesa) and encoded
by the ffmpeg that the ``imageio-ffmpeg`` wheel ships. Where neither can work here,
:func:`why_no_video` says why and nothing is written."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional

import numpy as np

from ..errors import FileError
from ._sim import q_to_mujoco

__all__ = ["why_no_video", "write_video", "VIDEO_FPS"]

VIDEO_FPS = 30
_BACKENDS = ("egl", "osmesa")


_PROBE = (
    "import mujoco; m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"0.1\"/></worldbody></mujoco>'); "
    "r = mujoco.Renderer(m, 8, 8); d = mujoco.MjData(m); mujoco.mj_forward(m, d); r.update_scene(d); r.render(); print('ok')"
)


def choose_backend() -> Optional[str]:
    """Sets MUJOCO_GL to the first headless backend (EGL, then OSMesa) that renders here, and
    returns None; else returns why none does. MuJoCo picks its GL backend when it is first
    imported, and a failing one can abort the process: each is tried in a child process, and
    this must run before anything here imports mujoco."""
    import subprocess
    import sys

    if "mujoco" in sys.modules and os.environ.get("MUJOCO_GL") not in _BACKENDS:
        return "MuJoCo was imported before a headless backend was chosen (set MUJOCO_GL=egl or osmesa first)"
    tried = []
    for backend in ([os.environ["MUJOCO_GL"]] if os.environ.get("MUJOCO_GL") in _BACKENDS else list(_BACKENDS)):
        env = dict(os.environ, MUJOCO_GL=backend, PYOPENGL_PLATFORM=backend)
        try:
            r = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True, text=True, timeout=60)
        except (OSError, subprocess.TimeoutExpired) as e:
            tried.append(f"{backend}: {e}")
            continue
        if r.returncode == 0 and r.stdout.strip().endswith("ok"):
            os.environ["MUJOCO_GL"] = backend
            os.environ.setdefault("PYOPENGL_PLATFORM", backend)
            return None
        last = (r.stderr.strip().splitlines() or [f"exit {r.returncode}"])[-1]
        tried.append(f"{backend}: {last}")
    return "MuJoCo cannot render headless here (" + "; ".join(tried) + ")"


def why_no_video() -> Optional[str]:
    """None when a video can be written here (a backend is chosen: :func:`choose_backend`),
    else why not."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return "no video encoder: the 'imageio-ffmpeg' package is not installed (pip install 'multiskill[physics]')"
    return choose_backend()


def write_video(sim, times: np.ndarray, Q: np.ndarray, path, width: int = 640, height: int = 480) -> int:
    """Renders configurations ``Q`` (ours, at ``times``) at VIDEO_FPS into ``path``; returns
    the number of frames. The camera follows the body's root."""
    import imageio_ffmpeg
    import mujoco

    if os.environ.get("MUJOCO_GL") not in _BACKENDS:
        why = why_no_video()
        if why is not None:
            raise FileError(f"{path}: no video written: {why}", path=str(path))
    renderer = mujoco.Renderer(sim.model, height, width)
    m = sim.model
    d = mujoco.MjData(m)
    cam = mujoco.MjvCamera()
    cam.distance = 3.0 * sim.com_height + 0.5 * sim.leg_length
    cam.elevation = -15.0
    cam.azimuth = 135.0
    frame_times = np.arange(times[0], times[-1] + 1e-9, 1.0 / VIDEO_FPS)
    idx = np.clip(np.searchsorted(times, frame_times), 0, len(times) - 1)
    p = Path(path)
    try:
        writer = imageio_ffmpeg.write_frames(str(p), (width, height), fps=VIDEO_FPS, macro_block_size=1, quality=7)
        writer.send(None)
    except OSError as e:
        raise FileError(f"{p}: cannot write: {e}", path=str(p)) from e
    n = 0
    try:
        for i in idx:
            d.qpos[:] = q_to_mujoco(Q[i])
            mujoco.mj_forward(m, d)
            cam.lookat[:] = d.qpos[:3]
            renderer.update_scene(d, camera=cam)
            writer.send(np.ascontiguousarray(renderer.render()))
            n += 1
    finally:
        writer.close()
        renderer.close()
    return n
