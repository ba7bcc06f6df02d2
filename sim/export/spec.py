"""What one export is: the law, the model, the sampled profile, the scenario, the C's form."""
from __future__ import annotations

import re
from dataclasses import dataclass

__all__ = ["ExportSpec", "ExportError", "C_KEYWORDS", "prefix_problem", "export_problem"]

#: C99's keywords (and C11's, which a C99 compiler in a newer mode also reserves).
C_KEYWORDS = frozenset((
    "auto break case char const continue default do double else enum extern float for goto "
    "if inline int long register restrict return short signed sizeof static struct switch "
    "typedef union unsigned void volatile while _Bool _Complex _Imaginary _Alignas _Alignof "
    "_Atomic _Generic _Noreturn _Static_assert _Thread_local").split())
_IDENTIFIER = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")
#: Longest prefix: C99 guarantees 31 significant characters of an external name, and the
#: longest public name is ``<prefix>_reference``.
MAX_PREFIX = 31 - len("_reference")


class ExportError(ValueError):
    """An export that cannot be made: the message says which part and why; ``flag`` is the
    command-line option it comes from."""

    def __init__(self, message: str, flag: str = "--prefix"):
        super().__init__(message)
        self.flag = flag


def prefix_problem(prefix: str) -> str | None:
    """Why ``prefix`` cannot name the exported C (None if it can): a C identifier that starts
    with a letter (names starting with ``_`` are the implementation's), is no C keyword, is
    not ``harness`` (the harness's file) and has at most :data:`MAX_PREFIX` characters."""
    if not _IDENTIFIER.match(prefix):
        return (f"{prefix!r} is not a C identifier (a letter, then letters, digits or "
                "underscores)")
    if prefix in C_KEYWORDS:
        return f"{prefix!r} is a C keyword"
    if prefix == "harness":
        return "'harness' is the harness's own name (harness.c); choose another prefix"
    if len(prefix) > MAX_PREFIX:
        return (f"{prefix!r} has {len(prefix)} characters; at most {MAX_PREFIX}, so that "
                f"{prefix}_reference stays within C99's 31 significant characters")
    return None


#: Most numbers a streamed scenario's reference table may hold (8 MiB of doubles).
MAX_TABLE = 1 << 20


def export_problem(profile, scenario, settings) -> tuple[str, str] | None:
    """``(flag, reason)`` if the law under ``profile`` for ``scenario`` over ``settings``
    cannot be exported, else None: the export is the engine's sampled-data controller (a
    profile with a ``[controller]`` or ``[sensor]`` key; without ``period`` it acts every
    step), and a reference the engine streams (via points, a recording) is tabulated at the
    control instants of the horizon, at most :data:`MAX_TABLE` numbers."""
    if profile is None or not profile.sampled:
        return ("--hardware", "the exported controller is the engine's sampled-data controller, "
                "which a profile with a [controller] period (or a [sensor] key) makes; "
                f"{'no profile was given' if profile is None else profile.source + ' has none'}"
                " (e.g. --hardware lab_any_arm)")
    if scenario.streamed:
        rows = settings.steps // profile.period_steps(settings.dt) + 1
        size = rows * 3 * scenario.n
        if size > MAX_TABLE:
            return ("--duration", f"case {scenario.name!r} has via points or a recording, "
                    f"which the C tabulates at every control instant: {rows} instants x "
                    f"{3 * scenario.n} numbers = {size} > {MAX_TABLE}; export a shorter "
                    "horizon")
    return None


@dataclass(frozen=True)
class ExportSpec:
    """One export: a law designed as the studies design it, on a model, under a sampled
    hardware profile, with the scenario its reference C and harness run.

    Attributes
    ----------
    model : sim.core.model.Model
        The arm (a committed name's, a URDF's or an identified model folder's).
    controller : str
        The registered law's name.
    profile : sim.engine.hardware.HardwareProfile
        The hardware profile; it must make a sampled-data controller
        (:func:`export_problem`), and fit the model and ``settings.dt``.
    settings : sim.engine.settings.SimulationSettings
        The step ``dt`` of the plant (and of the period's grid) and the harness's horizon.
    scenario : sim.core.scenarios.Scenario
        The case: its start and its references (sines and steps as the engine's expression;
        via points and recordings as the engine's samples at the control instants).
    prefix : str
        The C names' prefix (:func:`prefix_problem`).
    reading : str
        The reading of the paper the law is designed under (default ``"paper"``).
    feedforward : str
        The nominal-model feedforward added to the law (default ``"as-designed"``: none).
    single : bool
        Single precision (``float``) instead of double.
    """

    model: object
    controller: str
    profile: object
    settings: object
    scenario: object
    prefix: str
    reading: str = "paper"
    feedforward: str = "as-designed"
    single: bool = False

    def __post_init__(self):
        problem = prefix_problem(self.prefix)
        if problem:
            raise ExportError(problem, "--prefix")
        refused = export_problem(self.profile, self.scenario, self.settings)
        if refused:
            raise ExportError(refused[1], refused[0])
        self.profile.check(self.model.n, self.settings.dt)

    @property
    def real(self) -> str:
        """The C floating type of the controller: ``"float"`` or ``"double"``."""
        return "float" if self.single else "double"
