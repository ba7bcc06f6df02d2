"""A CasADi SX function as plain numbers, and rebuilt from them with arithmetic only.

CasADi's own serialisation (``Function.save``/``deserialize``) can describe any function,
an ``external`` one loaded from a shared library or a plugin included: deserialising it
runs native code. Files that people send each other (trajectories, results) and the model
folders armctl loads therefore never go through it. What they hold instead is the function's
*tape*, the straight-line program CasADi evaluates (``Function.instruction_*``):

    ops     (K, 4) int64    one instruction per row: (op, i0, i1, i2)
    consts  (K,)  float64   the value of each OP_CONST row (0 elsewhere)
    in_colind, in_row       the sparsity of every input (CSC, concatenated; ``in_sizes``
    out_colind, out_row     and ``out_sizes`` give each one's (rows, cols, nnz))

with, per ``op``:

    OP_CONST     w[i0] = consts[k]
    OP_INPUT     w[i0] = input[i1].nz[i2]
    OP_OUTPUT    output[i0].nz[i2] = w[i1]
    unary op     w[i0] = op(w[i1])
    binary op    w[i0] = op(w[i1], w[i2])

:func:`function_from_tape` accepts only the elementary operations of :data:`UNARY` and
:data:`BINARY` (no calls, no externals, no file names: nothing else can be expressed) and
checks every index before it builds the SX graph with ``SX.unary``/``SX.binary``, so a
tape is data: reading one can never load code. The rebuilt function has the same
algorithm, instruction for instruction, as the one the tape was taken from.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

__all__ = ["UNARY", "BINARY", "TapeError", "tape_of", "function_from_tape", "TAPE_KEYS"]

#: Elementary operations of one argument a tape may hold.
UNARY = frozenset(getattr(ca, f"OP_{name}") for name in (
    "ASSIGN", "NEG", "EXP", "LOG", "SQRT", "SQ", "TWICE", "SIN", "COS", "TAN", "ASIN", "ACOS",
    "ATAN", "FABS", "SIGN", "INV", "FLOOR", "CEIL", "SINH", "COSH", "TANH", "ASINH", "ACOSH",
    "ATANH", "ERF", "LOG1P", "EXPM1", "NOT"))
#: Elementary operations of two arguments a tape may hold.
BINARY = frozenset(getattr(ca, f"OP_{name}") for name in (
    "ADD", "SUB", "MUL", "DIV", "POW", "CONSTPOW", "ATAN2", "FMIN", "FMAX", "LT", "LE", "EQ",
    "NE", "AND", "OR", "IF_ELSE_ZERO", "COPYSIGN", "HYPOT", "FMOD"))
_CONST, _INPUT, _OUTPUT = ca.OP_CONST, ca.OP_INPUT, ca.OP_OUTPUT

#: The arrays of a tape, in the order they are stored.
TAPE_KEYS = ("ops", "consts", "in_sizes", "in_colind", "in_row", "out_sizes", "out_colind",
             "out_row")
#: The most instructions, and the largest work index, a tape may have (a 50-joint chain's
#: ``f`` has about 10**6).
MAX_INSTRUCTIONS = 50_000_000


class TapeError(ValueError):
    """A tape that is not a program of elementary operations over its inputs."""


def _sparsities(sparsities: list) -> dict:
    sizes = [(s.size1(), s.size2(), s.nnz()) for s in sparsities]
    return {"sizes": np.array(sizes, dtype=np.int64).reshape(-1, 3),
            "colind": np.concatenate([np.array(s.colind(), dtype=np.int64) for s in sparsities]
                                     or [np.zeros(0, np.int64)]),
            "row": np.concatenate([np.array(s.row(), dtype=np.int64) for s in sparsities]
                                  or [np.zeros(0, np.int64)])}


def tape_of(fun: ca.Function) -> dict:
    """The tape of ``fun`` (an SX function; an MX one is expanded first) as a dict of the
    arrays :data:`TAPE_KEYS` (see the module docstring)."""
    if not fun.is_a("SXFunction"):
        fun = fun.expand()
    K = fun.n_instructions()
    ops = np.zeros((K, 4), dtype=np.int64)
    consts = np.zeros(K)
    for k in range(K):
        op, args, res = fun.instruction_id(k), fun.instruction_input(k), fun.instruction_output(k)
        if op == _CONST:
            ops[k] = (op, res[0], 0, 0)
            consts[k] = fun.instruction_constant(k)
        elif op == _INPUT:
            ops[k] = (op, res[0], args[0], args[1])
        elif op == _OUTPUT:
            ops[k] = (op, res[0], args[0], res[1])
        elif op in UNARY:
            ops[k] = (op, res[0], args[0], 0)
        elif op in BINARY:
            ops[k] = (op, res[0], args[0], args[1])
        else:
            raise TapeError(f"{fun.name()}: instruction {k} (op {op}) is not an elementary "
                            "operation; only arithmetic graphs can be stored as a tape")
    ins = _sparsities([fun.sparsity_in(j) for j in range(fun.n_in())])
    outs = _sparsities([fun.sparsity_out(j) for j in range(fun.n_out())])
    return {"ops": ops, "consts": consts,
            "in_sizes": ins["sizes"], "in_colind": ins["colind"], "in_row": ins["row"],
            "out_sizes": outs["sizes"], "out_colind": outs["colind"], "out_row": outs["row"]}


def _array(tape: dict, key: str, dtype, ndim: int, where: str) -> np.ndarray:
    if key not in tape:
        raise TapeError(f"{where}: the tape has no {key!r}")
    value = np.asarray(tape[key])
    integral = np.dtype(dtype).kind == "i"
    if value.dtype.kind not in (("i", "u") if integral else ("f",)):
        raise TapeError(f"{where}: tape {key!r} must hold {'integers' if integral else 'floats'}"
                        f", got dtype {value.dtype}")
    if value.ndim != ndim:
        raise TapeError(f"{where}: tape {key!r} must have {ndim} dimension(s), got {value.shape}")
    return value.astype(dtype, copy=False)


def _build_sparsities(sizes: np.ndarray, colind: np.ndarray, row: np.ndarray, side: str,
                      where: str) -> list:
    if sizes.shape[1:] != (3,):
        raise TapeError(f"{where}: tape {side}_sizes must be (count, 3), got {sizes.shape}")
    out, c0, r0 = [], 0, 0
    for j, (rows, cols, nnz) in enumerate(sizes.tolist()):
        if not (0 <= rows <= 10**6 and 0 <= cols <= 10**6 and 0 <= nnz <= rows * cols):
            raise TapeError(f"{where}: {side}put {j} has an impossible size {rows}x{cols}, {nnz} nonzeros")
        ci, rr = colind[c0:c0 + cols + 1].tolist(), row[r0:r0 + nnz].tolist()
        c0, r0 = c0 + cols + 1, r0 + nnz
        if (len(ci) != cols + 1 or len(rr) != nnz or ci[0] != 0 or ci[-1] != nnz
                or any(b < a for a, b in zip(ci, ci[1:])) or any(not 0 <= r < rows for r in rr)):
            raise TapeError(f"{where}: {side}put {j}'s sparsity pattern is not a valid CSC pattern")
        for c in range(cols):  # rows strictly increasing within a column
            column = rr[ci[c]:ci[c + 1]]
            if any(b <= a for a, b in zip(column, column[1:])):
                raise TapeError(f"{where}: {side}put {j}'s rows are not increasing in column {c}")
        out.append(ca.Sparsity(rows, cols, ci, rr))
    if c0 != colind.size or r0 != row.size:
        raise TapeError(f"{where}: tape {side}_colind/{side}_row hold more entries than "
                        f"{side}_sizes describes")
    return out


def function_from_tape(name: str, tape: dict, names_in: list, names_out: list,
                       where: str = "tape") -> ca.Function:
    """Rebuild the SX function of :func:`tape_of` from its arrays, with the port names given.

    Every row is checked before use: its op is in :data:`UNARY` or :data:`BINARY` or is a
    constant, an input or an output; it reads only work entries already written, inputs
    and nonzeros that exist, and writes only outputs that exist. Anything else is a
    :class:`TapeError` naming ``where`` and the row.
    """
    ops = _array(tape, "ops", np.int64, 2, where)
    consts = _array(tape, "consts", np.float64, 1, where)
    if ops.shape[1:] != (4,) or consts.shape != (ops.shape[0],):
        raise TapeError(f"{where}: tape ops must be (K, 4) and consts (K,), got {ops.shape} "
                        f"and {consts.shape}")
    if ops.shape[0] > MAX_INSTRUCTIONS:
        raise TapeError(f"{where}: {ops.shape[0]} instructions, more than {MAX_INSTRUCTIONS}")
    ins = _build_sparsities(_array(tape, "in_sizes", np.int64, 2, where),
                            _array(tape, "in_colind", np.int64, 1, where),
                            _array(tape, "in_row", np.int64, 1, where), "in", where)
    outs_sp = _build_sparsities(_array(tape, "out_sizes", np.int64, 2, where),
                                _array(tape, "out_colind", np.int64, 1, where),
                                _array(tape, "out_row", np.int64, 1, where), "out", where)
    if len(names_in) != len(ins) or len(names_out) != len(outs_sp):
        raise TapeError(f"{where}: the tape has {len(ins)} inputs and {len(outs_sp)} outputs, "
                        f"the names {len(names_in)} and {len(names_out)}")
    symbols = [ca.SX.sym(n, s) for n, s in zip(names_in, ins)]
    inputs = [s.nonzeros() for s in symbols]
    outputs = [[ca.SX(0)] * s.nnz() for s in outs_sp]
    work: dict = {}

    def read(k: int, i: int):
        if i not in work:
            raise TapeError(f"{where}: instruction {k} reads work entry {i} before it is written")
        return work[i]

    for k, (op, i0, i1, i2) in enumerate(ops.tolist()):
        if op != _OUTPUT and not 0 <= i0 < MAX_INSTRUCTIONS:
            raise TapeError(f"{where}: instruction {k} writes work entry {i0}, out of range")
        if op == _CONST:
            work[i0] = ca.SX(float(consts[k]))
        elif op == _INPUT:
            if not (0 <= i1 < len(inputs) and 0 <= i2 < len(inputs[i1])):
                raise TapeError(f"{where}: instruction {k} reads input {i1} nonzero {i2}, "
                                "which does not exist")
            work[i0] = inputs[i1][i2]
        elif op == _OUTPUT:
            if not (0 <= i0 < len(outputs) and 0 <= i2 < len(outputs[i0])):
                raise TapeError(f"{where}: instruction {k} writes output {i0} nonzero {i2}, "
                                "which does not exist")
            outputs[i0][i2] = read(k, i1)
        elif op in UNARY:
            work[i0] = ca.SX.unary(op, read(k, i1))
        elif op in BINARY:
            work[i0] = ca.SX.binary(op, read(k, i1), read(k, i2))
        else:
            raise TapeError(f"{where}: instruction {k} has op {op}, which is not an elementary "
                            "operation (no calls, externals or plugins can be stored)")
    results = []
    for s, nz in zip(outs_sp, outputs):
        value = ca.SX(s)
        for j, entry in enumerate(nz):
            value.nz[j] = entry
        results.append(value)
    return ca.Function(name, symbols, results, list(names_in), list(names_out))
