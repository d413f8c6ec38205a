"""MP4 video of a run, rendered offscreen with MuJoCo (``MUJOCO_GL=egl``) after the run.

The run records the simulator's state at the video rate; here each state is put back into the
model and drawn from the scene's ``video`` camera, then encoded with ``imageio`` and the ffmpeg
that ``imageio-ffmpeg`` ships.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
import numpy.typing as npt  # noqa: E402

from lissom.sim.run import RunResult  # noqa: E402
from lissom.sim.scene import VIDEO_HEIGHT, VIDEO_WIDTH  # noqa: E402

__all__ = ["render_frames", "write_video"]


def render_frames(
    result: RunResult,
    indices: list[int] | None = None,
    *,
    progress: Callable[[float], None] | None = None,
) -> list[npt.NDArray[np.uint8]]:
    """RGB frames ``(height, width, 3)`` of the recorded states (all, or those at ``indices``)."""
    video = result.video
    if video is None or not video.t_s:
        raise ValueError("the run recorded no video states (simulate(..., record_video=True))")
    scene = result.scene
    model, data = scene.model, scene.data
    chosen = list(range(len(video.t_s))) if indices is None else indices
    renderer = mujoco.Renderer(model, VIDEO_HEIGHT, VIDEO_WIDTH)
    frames = []
    try:
        for n, i in enumerate(chosen):
            data.qpos[:] = video.qpos[i]
            data.qvel[:] = 0.0
            data.mocap_pos[:] = video.mocap_pos[i]
            data.mocap_quat[:] = video.mocap_quat[i]
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, camera="video")
            frames.append(renderer.render().copy())
            if progress is not None:
                progress((n + 1) / len(chosen))
    finally:
        # With osmesa, __del__ at exit prints a ctypes error unless closed explicitly.
        renderer.close()
    return frames


def write_video(
    result: RunResult, path: str | os.PathLike[str], *, progress: Callable[[float], None] | None = None
) -> Path:
    """Render every recorded state and write an H.264 MP4 at the scenario's video rate."""
    import imageio.v2 as imageio

    out = Path(path)
    fps = result.scenario.run.video_fps
    frames = render_frames(result, progress=progress)
    with imageio.get_writer(out, fps=fps, codec="libx264", quality=7, macro_block_size=16) as writer:
        for frame in frames:
            writer.append_data(frame)
    return out
