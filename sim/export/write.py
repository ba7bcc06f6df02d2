"""Write an export: design the law, build its functions, write the C, the harness, the Makefile.

:func:`write_export` designs the law of an :class:`~sim.export.spec.ExportSpec` exactly as
the studies do for the profile's loop timing
(:func:`sim.studies.common.runs.design_controller` with
:func:`~sim.studies.common.runs.loop_timing`), takes the engine's sub-graphs of it
(:func:`sim.export.functions.export_functions`) and writes into ``folder``:
``<prefix>.h``, ``<prefix>.c``, ``harness.c`` and ``Makefile``. Each file is written under a
temporary name and renamed (the folder itself is the command's, swapped in whole).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from sim.controllers import title
from sim.export.c_source import CSource, c_source
from sim.export.functions import ExportFunctions, export_functions
from sim.export.harness import harness_source, makefile
from sim.export.spec import ExportError, ExportSpec
from sim.studies.common.readings import resolve_reading
from sim.studies.common.runs import design_controller, loop_timing

__all__ = ["Export", "write_export", "write_atomic", "design", "state_bytes"]

#: Bytes of C's ``int`` (the state's ``started`` flag) on every target the export is built for.
_INT_BYTES = 4


@dataclass(frozen=True)
class Export:
    """What :func:`write_export` wrote.

    Attributes
    ----------
    controller : object
        The designed law (:class:`sim.controllers.base.Controller`).
    functions : ExportFunctions
    source : CSource
    files : tuple of Path
        The files written, in order.
    """

    spec: ExportSpec
    controller: object
    functions: ExportFunctions
    source: CSource
    files: tuple

    @property
    def state_bytes(self) -> int:
        """``sizeof(<prefix>_state)`` (:func:`state_bytes`)."""
        return state_bytes(self.functions, self.spec.single)


def state_bytes(functions: ExportFunctions, single: bool) -> int:
    """``sizeof(<prefix>_state)`` on targets with a 4-byte ``int``: the ``real`` entries
    (``xi``, at least one; ``q_prev``, ``v_filt`` and ``u_cmd``, n each; the delay line) and
    the ``started`` flag, padded to the alignment of ``real``."""
    f = functions
    size = 4 if single else 8
    reals = max(1, f.n_xi) + 3 * f.n + f.delay_slots * f.n
    raw = reals * size + _INT_BYTES
    return -(-raw // size) * size


def design(spec: ExportSpec):
    """The law of ``spec`` designed as the studies design it for the profile's loop timing."""
    timing = loop_timing(spec.settings, spec.profile)
    return design_controller(spec.controller, spec.model, resolve_reading(spec.reading), timing,
                             spec.feedforward)


def write_atomic(path: Path, text: str) -> None:
    """``text`` into ``path`` atomically (a temporary name beside it, then a rename)."""
    temporary = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    temporary.write_text(text)
    os.replace(temporary, path)


def write_export(spec: ExportSpec, folder: Path) -> Export:
    """Design the law of ``spec`` and write its export into ``folder`` (which exists).

    Raises
    ------
    ExportError
        A part of the law has no C translation (an operation the engine's C writer does
        not know); the message names the law and the operation.
    """
    law = design(spec)
    functions = export_functions(spec.model, law, spec.profile, spec.settings.dt, spec.scenario,
                                 spec.settings.steps)
    summary = (f"Designed for a control period of {functions.period:g} s and a delay of "
               f"{spec.profile.delay} period(s) (hardware profile {Path(spec.profile.source).name}, "
               f"reading {spec.reading!r}, feedforward {spec.feedforward!r}); "
               f"{spec.real} precision.")
    try:
        source = c_source(functions, spec.prefix, title=title(spec.controller),
                          model=spec.model.name, summary=summary, scenario=spec.scenario.name,
                          single=spec.single)
        harness = harness_source(functions, spec.prefix, spec.model.name, spec.settings.steps)
    except NotImplementedError as err:
        raise ExportError(f"{spec.controller} on {spec.model.name} cannot be exported: {err}",
                          "--controller") from None
    folder = Path(folder)
    texts = {f"{spec.prefix}.h": source.header, f"{spec.prefix}.c": source.source,
             "harness.c": harness, "Makefile": makefile(spec.prefix)}
    for name, text in texts.items():
        write_atomic(folder / name, text)
    return Export(spec=spec, controller=law, functions=functions, source=source,
                  files=tuple(folder / name for name in texts))
