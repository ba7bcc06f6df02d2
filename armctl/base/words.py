"""Lists and counts in messages as a reader writes them: ``a, b or c``, ``1 run``, ``9 runs``.

A Python repr (``['compiled']``, ``['.gif', '.mp4']``) is not a sentence; these are.
"""
from __future__ import annotations

from typing import Iterable

__all__ = ["listing", "plural"]


def listing(items: Iterable, last: str = "or") -> str:
    """The items as text joined by commas, the last two by ``last``.

    >>> listing([".gif", ".mp4", ".html"]), listing(["compiled"]), listing(["a", "b"], "and")
    ('.gif, .mp4 or .html', 'compiled', 'a and b')
    """
    words = [str(i) for i in items]
    if len(words) <= 1:
        return "".join(words)
    return f"{', '.join(words[:-1])} {last} {words[-1]}"


def plural(count: int, word: str, many: str | None = None) -> str:
    """``count`` and ``word``, plural unless the count is 1 (``many``: an irregular plural).

    >>> plural(1, "run"), plural(9, "run"), plural(0, "sample"), plural(2, "lane group", "lane groups")
    ('1 run', '9 runs', '0 samples', '2 lane groups')
    """
    return f"{count} {word if count == 1 else many or word + 's'}"
