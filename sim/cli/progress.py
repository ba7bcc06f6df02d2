"""The one progress bar of the command-line tools: tqdm on stderr when it is a terminal,
else a plain line on stderr every :data:`EVERY` seconds (a log, CI, ``nohup``)."""
from __future__ import annotations

import sys
import time

from armctl.base.words import plural

__all__ = ["progress_bar", "frame_bar", "EVERY", "ProgressLines"]

#: Seconds between two progress lines when stderr is not a terminal
EVERY = 15.0


class ProgressLines:
    """``update(k)`` and ``close()`` as tqdm's, writing ``armctl: 36 of 180 runs (20 %),
    12 s`` to ``stream`` at most once per ``every`` seconds of ``clock`` (the first after
    ``every`` seconds: a short command prints none)."""

    def __init__(self, total: int | None, unit: str, description: str | None = None, *,
                 every: float = EVERY, stream=None, clock=time.monotonic):
        self.total, self.unit, self.description = total, unit.rstrip("s"), description
        self.every, self.stream, self.clock = every, stream or sys.stderr, clock
        self.n, self.start, self.postfix = 0, clock(), ""  # n: done so far, as tqdm's
        self.last = self.start

    def update(self, k: int = 1) -> None:
        self.n += k
        now = self.clock()
        if now - self.last >= self.every:
            self.last = now
            what = f"{self.description}: " if self.description else ""
            count = (f"{self.n} of {plural(self.total, self.unit)} "
                     f"({100 * self.n / self.total:.0f} %)" if self.total else
                     plural(self.n, self.unit))
            more = f"; {self.postfix}" if self.postfix else ""
            print(f"armctl: {what}{count}, {now - self.start:.0f} s{more}", file=self.stream,
                  flush=True)

    def set_postfix_str(self, text: str) -> None:
        self.postfix = text

    def close(self) -> None:
        pass


def progress_bar(total: int | None, unit: str, *, quiet: bool = False, description: str | None = None):
    """A ``tqdm`` bar over ``total`` ``unit``s on stderr when it is a terminal, else
    :class:`ProgressLines`; silent with ``quiet``. Use ``bar.update(k)``,
    ``bar.set_postfix_str(text)``, ``bar.close()``."""
    if not quiet and not sys.stderr.isatty():
        return ProgressLines(total, unit, description)
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, desc=description, file=sys.stderr, dynamic_ncols=True,
                disable=quiet, leave=False)


def frame_bar(quiet: bool = False):
    """A factory ``frames -> bar`` of the animation's progress bars (or None when ``quiet``)."""
    if quiet:
        return None
    return lambda frames: progress_bar(frames, "frame", description="animation")
