"""The one progress bar of the command-line tools (tqdm, on stderr, only on a terminal)."""
from __future__ import annotations

import sys

__all__ = ["progress_bar", "frame_bar"]


def progress_bar(total: int | None, unit: str, *, quiet: bool = False, description: str | None = None):
    """A ``tqdm`` bar over ``total`` ``unit``s, silent when stderr is not a terminal or
    ``quiet`` is set; use ``bar.update(k)``, ``bar.set_postfix_str(text)``, ``bar.close()``."""
    from tqdm import tqdm

    return tqdm(total=total, unit=unit, desc=description, file=sys.stderr, dynamic_ncols=True,
                disable=quiet or not sys.stderr.isatty(), leave=False)


def frame_bar(quiet: bool = False):
    """A factory ``frames -> bar`` of the animation's progress bars (or None when ``quiet``)."""
    if quiet:
        return None
    return lambda frames: progress_bar(frames, "frame", description="animation")
