"""A tiny text progress bar (no dependency): ``bar = ProgressBar("simulating"); bar(0.5)``."""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["ProgressBar"]


class ProgressBar:
    """Redraws one line on ``stream`` when the shown percentage changes; silent when disabled.

    Called with the fraction done in [0, 1]; ``1.0`` finishes the line.
    """

    def __init__(
        self, label: str, *, stream: TextIO | None = None, enabled: bool = True, width: int = 30
    ) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = enabled
        self.width = width
        self._shown = -1
        self._start = time.perf_counter()

    def __call__(self, fraction: float) -> None:
        if not self.enabled:
            return
        fraction = min(max(fraction, 0.0), 1.0)
        percent = int(fraction * 100)
        if percent == self._shown:
            return
        self._shown = percent
        filled = int(fraction * self.width)
        elapsed = time.perf_counter() - self._start
        # The time left, assuming the rest goes as fast as what is done.
        left = f", {elapsed * (1.0 - fraction) / fraction:5.0f} s left" if 0.0 < fraction < 1.0 else ""
        line = (
            f"\r{self.label:<22} [{'#' * filled}{'.' * (self.width - filled)}] {percent:3d}% "
            f"{elapsed:5.1f} s{left}"
        )
        self.stream.write(line)
        if percent >= 100:
            self.stream.write("\n")
        self.stream.flush()
