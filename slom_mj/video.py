"""Video files and notebooks: write frames as mp4 or GIF, read them back, show them.

Importing this module (or `slom_mj.render`) points mediapy at an ffmpeg when the machine
has none of its own (imageio-ffmpeg ships one), so plain `mediapy.write_video` works too.
Needs the extra ``slom_mj[render]``.
"""
from __future__ import annotations

import shutil

import numpy as np

from .errors import InputError


def ffmpeg_exe() -> str:
    """The system's ffmpeg, or the one imageio-ffmpeg ships."""
    exe = shutil.which("ffmpeg")
    if exe is None:
        import imageio_ffmpeg
        exe = imageio_ffmpeg.get_ffmpeg_exe()
    return exe


def _mediapy():
    """mediapy, pointed at an ffmpeg."""
    import mediapy
    mediapy.set_ffmpeg(ffmpeg_exe())
    return mediapy


def _point_mediapy_at_ffmpeg() -> None:
    """With slom_mj.render imported, plain mediapy.write_video works on a machine without a
    system ffmpeg too (it then uses the one imageio-ffmpeg ships)."""
    import importlib.util
    if shutil.which("ffmpeg") is None and importlib.util.find_spec("mediapy") and \
            importlib.util.find_spec("imageio_ffmpeg"):
        _mediapy()


_point_mediapy_at_ffmpeg()


VIDEO_SUFFIXES = (".mp4", ".gif", ".mov", ".mkv", ".webm")   # what ffmpeg writes here, by the name
# the codec a container needs where mediapy's default (h264) is not one it takes: WebM holds
# VP8, VP9 or AV1 only (each suffix is written in a test)
CODECS = {".webm": dict(codec="vp9")}


def write_video(path: str, frames, fps: float = 30.0, gif: bool | None = None) -> None:
    """Write frames as an mp4, or a GIF (by default when the name ends in .gif), whole or not
    at all: the video is made beside the target and renamed over it when complete."""
    import os
    import tempfile
    from .outputs import UMASK, writable_target
    if not isinstance(path, (str, os.PathLike)) or str(path) in ("", "-"):
        raise InputError(f"write_video path={path!r}: give a file name ending in {' or '.join(VIDEO_SUFFIXES)}")
    path = str(path)
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in VIDEO_SUFFIXES:
        raise InputError(f"write_video {path!r}: the name must end in {' or '.join(VIDEO_SUFFIXES)} "
                         "(ffmpeg picks the format by it)")
    gif = suffix == ".gif" if gif is None else gif
    check_fps(fps, "write_video fps")
    _check_frames(frames, f"write_video {path!r}")
    target = writable_target(path)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(target), prefix=f".{os.path.basename(target)}.",
                               suffix=suffix)
    os.close(fd)
    try:
        _mediapy().write_video(tmp, frames, fps=fps, **(dict(codec="gif") if gif else CODECS.get(suffix, {})))
        os.chmod(tmp, 0o666 & ~UMASK)     # as open() would make it, like every other output (mkstemp: 0600)
        os.replace(tmp, target)
    except RuntimeError as exc:      # ffmpeg's own failure, in its many lines
        raise InputError(f"write_video {path!r}: ffmpeg could not write it "
                         f"({' '.join(str(exc).split())[:200]})") from None
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


FPS_RANGE = (1.0, 240.0)  # frames a second of simulated time


def check_fps(fps, what: str = "fps") -> float:
    """A frame rate: a number in FPS_RANGE (ValueError naming `what` otherwise)."""
    lo, hi = FPS_RANGE
    if isinstance(fps, bool) or not isinstance(fps, (int, float, np.floating)) or not lo <= fps <= hi:
        raise InputError(f"{what} {fps!r}: must be a number of frames a second in [{lo:g}, {hi:g}]")
    return float(fps)


def _check_frames(frames, what: str, verb: str = "write") -> None:
    """Frames to write or show: a non-empty sequence (or array) of images, each height x
    width x 3 (or 4) numbers, as `render.render` returns them."""
    try:
        n = len(frames)
    except TypeError:
        raise InputError(f"{what}: frames={frames!r}: expected a list or array of images "
                         "(slom_mj.render.render returns one)") from None
    if n == 0:
        raise InputError(f"{what}: no frames to {verb}")
    first = np.asarray(frames[0])
    if first.ndim != 3 or first.shape[-1] not in (3, 4) or first.dtype.kind not in "uif":
        raise InputError(f"{what}: a frame of shape {first.shape} ({first.dtype}): expected height x width x 3 "
                         "(or 4) numbers")
    if first.dtype.kind == "f":
        for k, f in enumerate(frames):
            f = np.asarray(f)
            if not np.all(np.isfinite(f)):
                raise InputError(f"{what}: frame {k} holds NaN or infinite values: a frame's numbers must be "
                                 "finite (0..255, or 0..1 for floats)")


def show(frames, fps: float = 30.0) -> None:
    """Display frames in a Jupyter notebook."""
    _check_frames(frames, "show", "show")
    _mediapy().show_video(frames, fps=fps)


def read_frames(path: str) -> np.ndarray:
    """Decode a written video back into frames (N, H, W, 3), uint8: GIFs with Pillow, the
    rest with ffmpeg (mediapy's reader passes an option current ffmpeg no longer knows)."""
    import re
    import subprocess
    if path.endswith(".gif"):
        from PIL import Image, ImageSequence
        with Image.open(path) as im:
            return np.array([np.asarray(f.convert("RGB")) for f in ImageSequence.Iterator(im)])
    probe = subprocess.run([ffmpeg_exe(), "-i", path], capture_output=True, text=True)
    m = re.search(r"Video: .*?, (\d+)x(\d+)", probe.stderr)
    if m is None:
        raise InputError(f"{path!r} does not decode as a video")
    w, h = int(m.group(1)), int(m.group(2))
    raw = subprocess.run([ffmpeg_exe(), "-v", "error", "-i", path, "-f", "rawvideo", "-pix_fmt", "rgb24", "-"],
                         capture_output=True, check=True).stdout
    return np.frombuffer(raw, np.uint8).reshape(-1, h, w, 3)
