"""The body of one exported C function: the engine's statement-by-statement C, retyped.

:func:`sim.engine.backends.codegen.function_source` writes a CasADi SX function as one C
statement per instruction on local work variables, with CasADi's semantics for every
operation, which is what the engine compiles: the exported controller computes the same
bits. :func:`function_body` takes that C and gives it the export's floating type (the
``<prefix>_real`` of the header): for single precision, the libm calls become their ``f``
forms (``sinf``, ...) and the literals inside expressions ``float`` literals, so no
statement is computed in double. The work variables are locals, so the function keeps no
state between calls (re-entrant) and needs no CasADi runtime.
"""
from __future__ import annotations

import re

from sim.engine.backends.codegen import UNARY_LIBM, function_source

__all__ = ["function_body", "LIBM"]

#: Every libm function the engine's C may call (one or two arguments).
LIBM = tuple(sorted({*UNARY_LIBM.values(), "sqrt", "floor", "ceil", "fabs", "pow", "atan2",
                     "fmod", "hypot", "copysign", "remainder"}))
_CALL = re.compile(r"\b(" + "|".join(LIBM) + r")\(")
# the literals the engine writes inside expressions (constants are assigned to work
# variables first): 2.*a, 1./a and sign's -1. / 1.
_LITERAL = re.compile(r"(?<![\w.])(1|2)\.(?=[*/ ])")


def function_body(fun, name: str, real: str, single: bool) -> str:
    """``static inline void name(const real* const* restrict arg, real* const* restrict
    res)``: the algorithm of the SX function ``fun`` (dense inputs and outputs; ``arg[i]``
    points at input ``i``, ``res[j]`` at output ``j``) in the floating type ``real``;
    ``single`` when ``real`` is ``float``."""
    source = function_source(fun, name).replace("double", real)
    if single:
        source = _CALL.sub(lambda m: m.group(1) + "f(", source)
        source = _LITERAL.sub(lambda m: m.group(1) + ".f", source)
    return source
