"""The frame loop shared by the render commands, with a progress line.

``Progress`` reports frame i/N, the time per frame and the time left; on a terminal it
rewrites one line, in a log (Allrun pipes through ``tee``) it writes one line per frame.
``render_loop`` is the pyvista loop: draw a frame, take the screenshot, save the PNG,
append it to the mp4.
"""
from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Callable, Iterable, Sequence, TypeVar

T = TypeVar("T")


def format_seconds(s: float) -> str:
    s = max(0, int(round(s)))
    h, rem = divmod(s, 3600)
    return f"{h}:{rem // 60:02d}:{rem % 60:02d}" if h else f"{rem // 60}:{rem % 60:02d}"


class Progress:
    """``for item in Progress(items): ...`` prints ``[i/N] note  (x s/frame, m:ss left)``.

    The body sets ``progress.note`` (e.g. the PNG written) for the line of its item.
    ``skipped(item, why)`` counts an item that cost nothing (a resumed frame) without
    letting it shorten the estimate.
    """

    def __init__(self, items: Sequence[T], quiet: bool = False, stream=None):
        self.items = list(items)
        self.quiet = quiet
        self.stream = stream or sys.stdout
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.note = ""
        self.done = 0       # items the estimate is based on
        self.busy = 0.0     # seconds spent on them
        self._skip = False

    def skipped(self, note: str) -> None:
        self._skip = True
        self.note = note

    def __iter__(self) -> Iterable[T]:
        n = len(self.items)
        t_all = time.monotonic()
        for k, item in enumerate(self.items, 1):
            self.note, self._skip = "", False
            t0 = time.monotonic()
            yield item
            if not self._skip:
                self.done += 1
                self.busy += time.monotonic() - t0
            self._report(k, n)
        if not self.quiet and n:
            end = "\n" if self.tty else ""
            print(f"{end}{n} frame(s) in {format_seconds(time.monotonic() - t_all)}",
                  file=self.stream, flush=True)

    def _report(self, k: int, n: int) -> None:
        if self.quiet:
            return
        timing = ""
        if self.done:
            per = self.busy / self.done
            # the items still to do are assumed to cost as much as the rendered ones
            timing = f"  ({per:.1f} s/frame, {format_seconds(per * (n - k))} left)"
        line = f"[{k:{len(str(n))}d}/{n}] {self.note}{timing}"
        if self.tty:
            print("\r\033[K" + line, end="", file=self.stream, flush=True)
        else:
            print(line, file=self.stream, flush=True)


def render_loop(pl, frames: Sequence[T], draw: Callable[[T], None], png_for: Callable[[T], Path],
                describe: Callable[[T], str], video: Path | None, fps: float,
                quiet: bool = False) -> int:
    """Render ``frames`` with the pyvista plotter ``pl``; return the number of frames written.

    ``draw(frame)`` updates the scene without rendering it (``render=False`` on every
    ``add_mesh``/``add_text``/``remove_actor``: by default pyvista renders the whole scene at
    each of them, in software GL on a headless machine two or three times a frame); the loop
    renders once and takes the screenshot. The loop saves ``png_for(frame)`` and appends the
    image to the mp4 ``video`` (None: PNGs only).  The plotter and the writer are closed
    whatever happens.
    """
    from .video import VideoWriter, save_png

    writer = VideoWriter(video, fps=fps) if video is not None else None
    progress = Progress(frames, quiet=quiet)
    try:
        for fr in progress:
            draw(fr)
            pl.render()  # the one render of the frame (the screenshot reads the last one)
            img = pl.screenshot(return_img=True)
            png = png_for(fr)
            save_png(png, img)
            if writer:
                writer.append(img)
            progress.note = f"{describe(fr)} -> {png}"
    finally:
        if writer:
            writer.close()
        pl.close()
    if writer and not quiet:
        print(f"video: {writer.path} ({writer.count} frames, {fps:g} fps)")
    return len(frames)
