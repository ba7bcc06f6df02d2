"""C for a CasADi SX function, evaluated on one run or on W runs in SIMD lanes.

CasADi exposes a function's algorithm instruction by instruction
(``Function.instruction_id``, ``instruction_input``, ``instruction_output``,
``instruction_constant``). :func:`function_source` writes each instruction as one C
statement on a local work variable, with CasADi's own semantics for every operation
(``sign(0) = 0``, ``if_else_zero(c, x) = c ? x : 0`` with NaN counting as true, booleans as
0.0/1.0, ``fmin``/``fmax`` returning the non-NaN operand), so the scalar code computes the
same bits as CasADi's code generator and virtual machine (tested). It is used instead of
CasADi's generated C because it reads and writes the caller's arrays directly (no null
checks per entry) and compiles into the driver loop.

With ``width = W > 1`` each work variable is a GCC vector of W doubles: run ``l`` is lane
``l`` of every variable and array entry ``j`` of lane ``l`` sits at ``a[j * W + l]``.
Arithmetic, comparisons, selects, ``fabs``, ``floor``, ``sqrt`` and the min/max are
evaluated lane-wise with the same IEEE results as the scalar code. Transcendental functions
are either called per lane from the same libm (``math="exact"``: lanes equal the scalar
engine bit for bit) or taken from glibc's vector math library libmvec (``math="fast"``,
documented to 4 ulp: lanes agree with the scalar engine to rounding).
"""
from __future__ import annotations

import casadi as ca

__all__ = ["function_source", "hoisted_source", "invariant_instructions", "passthrough_entries",
           "varying_operations", "vector_preamble",
           "LIBMVEC", "UNARY_LIBM"]

_OP = {getattr(ca, name): name[3:] for name in dir(ca) if name.startswith("OP_")}

#: libm functions of one argument, by CasADi operation.
UNARY_LIBM = {"SIN": "sin", "COS": "cos", "TAN": "tan", "EXP": "exp", "LOG": "log",
              "ASIN": "asin", "ACOS": "acos", "ATAN": "atan", "SINH": "sinh", "COSH": "cosh",
              "TANH": "tanh", "ERF": "erf", "EXPM1": "expm1", "LOG1P": "log1p",
              "ASINH": "asinh", "ACOSH": "acosh", "ATANH": "atanh"}
_BINARY_LIBM = {"POW": "pow", "CONSTPOW": "pow", "ATAN2": "atan2", "FMOD": "fmod",
                "HYPOT": "hypot", "COPYSIGN": "copysign", "REMAINDER": "remainder"}
#: libmvec variants (glibc) of the transcendental functions, by lane count: the x86-64
#: vector ABI's names for SSE4 (2), AVX2 (4) and AVX-512 (8 lanes).
LIBMVEC = {2: "_ZGVbN2v_", 4: "_ZGVdN4v_", 8: "_ZGVeN8v_"}
_LIBMVEC_FUNCTIONS = ("sin", "cos", "exp", "log")

_SCALAR = {
    "ADD": "{a}+{b}", "SUB": "{a}-{b}", "MUL": "{a}*{b}", "DIV": "{a}/{b}", "NEG": "-{a}",
    "TWICE": "2.*{a}", "SQ": "{a}*{a}", "SQRT": "sqrt({a})", "INV": "1./{a}",
    "FABS": "fabs({a})", "FLOOR": "floor({a})", "CEIL": "ceil({a})",
    "SIGN": "({a}<0 ? -1. : {a}>0 ? 1. : {a})",
    # fmin/fmax inline (a libm call each otherwise), with glibc's results bit for bit:
    # the non-NaN operand, and the second one on ties (signed zeros included)
    "FMIN": "({a}<{b}||{b}!={b} ? {a} : {b})", "FMAX": "({a}>{b}||{b}!={b} ? {a} : {b})",
    "LT": "({a}<{b})", "LE": "({a}<={b})", "EQ": "({a}=={b})", "NE": "({a}!={b})",
    "NOT": "(!{a})", "AND": "({a}&&{b})", "OR": "({a}||{b})",
    "IF_ELSE_ZERO": "({a}?{b}:0)", "ASSIGN": "{a}",
}
_VECTOR = {
    "ADD": "{a}+{b}", "SUB": "{a}-{b}", "MUL": "{a}*{b}", "DIV": "{a}/{b}", "NEG": "-{a}",
    "TWICE": "V_TWO*{a}", "SQ": "{a}*{a}", "SQRT": "v_sqrt({a})", "INV": "V_ONE/{a}",
    "FABS": "v_fabs({a})", "FLOOR": "v_floor({a})", "CEIL": "v_ceil({a})",
    "SIGN": "v_sign({a})", "FMIN": "v_fmin({a},{b})", "FMAX": "v_fmax({a},{b})",
    "LT": "V_BOOL({a}<{b})", "LE": "V_BOOL({a}<={b})", "EQ": "V_BOOL({a}=={b})",
    "NE": "V_BOOL({a}!={b})", "NOT": "V_BOOL({a}==V_ZERO)",
    "AND": "V_BOOL(({a}!=V_ZERO)&({b}!=V_ZERO))", "OR": "V_BOOL(({a}!=V_ZERO)|({b}!=V_ZERO))",
    "IF_ELSE_ZERO": "V_SELECT({a}!=V_ZERO,{b})", "ASSIGN": "{a}",
}


def vector_preamble(width: int, math: str) -> str:
    """Types and helpers of :func:`function_source` for ``width`` lanes (C, GCC vectors)."""
    fast = math == "fast"
    lines = [
        f"#define V_W {width}",
        f"typedef double vd __attribute__((vector_size({8 * width})));",
        f"typedef long long vl __attribute__((vector_size({8 * width})));",
        f"typedef double vd_u __attribute__((vector_size({8 * width}), aligned(8)));",
        "#define V_LOAD(p) (*(const vd_u*)(p))",
        "#define V_STORE(p, v) (*(vd_u*)(p) = (v))",
        "#define V_SPLAT(c) ((vd){" + ", ".join(["(c)"] * width) + "})",
        "#define V_ZERO V_SPLAT(0.)",
        "#define V_ONE V_SPLAT(1.)",
        "#define V_TWO V_SPLAT(2.)",
        "#define V_BOOL(m) ((vd)((vl)(m) & (vl)V_ONE))",
        "#define V_SELECT(m, x) ((vd)((vl)(m) & (vl)(x)))",
        "static inline vd v_blend(vl m, vd x, vd y) { return (vd)((m & (vl)x) | (~m & (vl)y)); }",
        "static inline vd v_fabs(vd x) { return (vd)((vl)x & ~(vl)V_SPLAT(-0.)); }",
        "static inline vd v_sign(vd x) {",
        "  return v_blend(x < V_ZERO, V_SPLAT(-1.), v_blend(x > V_ZERO, V_ONE, x)); }",
        # fmin/fmax as glibc's x86-64 fmin: x < y ? x : y, and the other operand for a NaN
        "static inline vd v_fmin(vd x, vd y) {",
        "  return v_blend(y != y, x, v_blend(x != x, y, v_blend(x < y, x, y))); }",
        "static inline vd v_fmax(vd x, vd y) {",
        "  return v_blend(y != y, x, v_blend(x != x, y, v_blend(x > y, x, y))); }",
    ]
    for name, call in (("sqrt", "__builtin_sqrt"), ("floor", "__builtin_floor"),
                       ("ceil", "__builtin_ceil")):
        # GCC turns these loops into one vector instruction (exact in IEEE arithmetic)
        lines.append(f"static inline vd v_{name}(vd x) {{ vd r; for (int l = 0; l < V_W; ++l) "
                     f"r[l] = {call}(x[l]); return r; }}")
    for op, fn in UNARY_LIBM.items():
        if fast and fn in _LIBMVEC_FUNCTIONS and width in LIBMVEC:
            lines.append(f"vd {LIBMVEC[width]}{fn}(vd);")
            lines.append(f"static inline vd v_{fn}(vd x) {{ return {LIBMVEC[width]}{fn}(x); }}")
        else:
            lines.append(f"static inline vd v_{fn}(vd x) {{ vd r; for (int l = 0; l < V_W; ++l) "
                         f"r[l] = {fn}(x[l]); return r; }}")
    for op, fn in _BINARY_LIBM.items():
        if op == "CONSTPOW":
            continue
        lines.append(f"static inline vd v_{fn}(vd x, vd y) {{ vd r; for (int l = 0; l < V_W; "
                     f"++l) r[l] = {fn}(x[l], y[l]); return r; }}")
    return "\n".join(lines) + "\n"


def _expression(op: str, a: str, b: str, vector: bool) -> str:
    table = _VECTOR if vector else _SCALAR
    if op in table:
        return table[op].format(a=a, b=b)
    if op in UNARY_LIBM:
        return f"{'v_' if vector else ''}{UNARY_LIBM[op]}({a})"
    if op in _BINARY_LIBM:
        return f"{'v_' if vector else ''}{_BINARY_LIBM[op]}({a},{b})"
    raise NotImplementedError(f"operation OP_{op} has no C translation in sim.engine.backends.codegen")


def _literal(value: float) -> str:
    if value != value:
        return "NAN"
    if value in (float("inf"), float("-inf")):
        return "INFINITY" if value > 0 else "-INFINITY"
    return repr(float(value))


def _statement(fun: ca.Function, k: int, op: str, read, vector: bool) -> str:
    """Instruction ``k`` (not INPUT or OUTPUT) as one C statement; ``read(i)`` is the C of the
    value instruction ``k`` reads from work variable ``i``."""
    outs = fun.instruction_output(k)
    if op == "CONST":
        c = _literal(fun.instruction_constant(k))
        return f"  w{outs[0]} = {'V_SPLAT(' + c + ')' if vector else c};"
    if op == "PARAMETER" or op == "CALL":
        raise NotImplementedError(f"OP_{op} in {fun.name()}: expand the function first")
    ins = fun.instruction_input(k)
    a = read(ins[0])
    b = read(ins[1]) if len(ins) > 1 else ""
    return f"  w{outs[0]} = {_expression(op, a, b, vector)};"


def _input(ins, vector: bool) -> str:
    index = f"{ins[1]} * V_W" if vector else f"{ins[1]}"
    return f"V_LOAD(arg[{ins[0]}] + {index})" if vector else f"arg[{ins[0]}][{index}]"


def _check(fun: ca.Function) -> None:
    if not fun.is_a("SXFunction"):
        raise TypeError(f"{fun.name()} is not an SX function")
    for i in range(fun.n_in()):
        if not fun.sparsity_in(i).is_dense():
            raise ValueError(f"input {fun.name_in(i)} of {fun.name()} is not dense")


def function_source(fun: ca.Function, name: str, width: int = 1) -> str:
    """``static inline void name(const double* const* restrict arg, double* const* restrict
    res)``: the algorithm of the SX function ``fun`` (dense inputs and outputs), on ``width`` lanes.

    ``arg[i]`` points at input ``i`` and ``res[j]`` at output ``j`` (entry ``k`` of lane ``l``
    at index ``k * width + l``). With ``width > 1`` the C needs :func:`vector_preamble`.
    """
    _check(fun)
    vector = width > 1
    kind = "vd" if vector else "double"
    lines = [f"static inline void {name}(const double* const* restrict arg, "
             "double* const* restrict res) {"]
    work = fun.sz_w()
    if work:
        lines.append(f"  {kind} " + ", ".join(f"w{i}" for i in range(work)) + ";")
    for k in range(fun.n_instructions()):
        op = _OP[fun.instruction_id(k)]
        ins, outs = fun.instruction_input(k), fun.instruction_output(k)
        if op == "INPUT":
            lines.append(f"  w{outs[0]} = {_input(ins, vector)};")
        elif op == "OUTPUT":
            if vector:
                lines.append(f"  V_STORE(res[{outs[0]}] + {outs[1]} * V_W, w{ins[0]});")
            else:
                lines.append(f"  res[{outs[0]}][{outs[1]}] = w{ins[0]};")
        else:
            lines.append(_statement(fun, k, op, lambda i: f"w{i}", vector))
    lines.append("}")
    return "\n".join(lines) + "\n"


def passthrough_entries(fun: ca.Function, state_in: int, state_out: int) -> frozenset[int]:
    """Entries ``i`` of input ``state_in`` that ``fun`` writes unchanged to entry ``i`` of
    output ``state_out``: the entries of a carried state that every step leaves as they are."""
    current, same = {}, set()
    for k in range(fun.n_instructions()):
        op = _OP[fun.instruction_id(k)]
        ins, outs = fun.instruction_input(k), fun.instruction_output(k)
        if op == "OUTPUT":
            if outs[0] == state_out and current.get(ins[0]) == (state_in, outs[1]):
                same.add(outs[1])
        elif outs:
            current[outs[0]] = (ins[0], ins[1]) if op == "INPUT" else None
    return frozenset(same)


def invariant_instructions(fun: ca.Function, invariant_inputs, invariant_entries=()):
    """Which instructions of the SX function ``fun`` are invariant over a loop: those whose
    operands all derive from the inputs ``invariant_inputs`` (indices), the entries
    ``invariant_entries`` (pairs ``(input, entry)``) and constants (:func:`hoisted_source`).

    Returns ``(ops, fixed, reads)``, one entry per instruction ``k``: its operation's name
    (``"MUL"``, ``"INPUT"``, ...), whether it is invariant, and the instructions whose results
    it reads (in operand order)."""
    invariant_inputs, invariant_entries = set(invariant_inputs), set(invariant_entries)
    n = fun.n_instructions()
    ops = [_OP[fun.instruction_id(k)] for k in range(n)]
    fixed = [False] * n         # instruction k is invariant
    reads = [()] * n            # the instruction that last wrote each work variable k reads
    last = {}                   # work variable -> instruction that last wrote it
    for k in range(n):
        op, ins, outs = ops[k], fun.instruction_input(k), fun.instruction_output(k)
        if op == "INPUT":
            fixed[k] = ins[0] in invariant_inputs or (ins[0], ins[1]) in invariant_entries
        elif op == "CONST":
            fixed[k] = True
        else:
            reads[k] = tuple(last[i] for i in ins if i >= 0)
            fixed[k] = op != "OUTPUT" and all(fixed[j] for j in reads[k])
        if op != "OUTPUT":
            last[outs[0]] = k
    return ops, fixed, reads


def varying_operations(fun: ca.Function, invariant_inputs) -> int:
    """The operations of ``fun`` a call evaluates once the invariant part
    (:func:`invariant_instructions` of the inputs ``invariant_inputs``) is hoisted out of
    the loop: every instruction but the inputs, outputs, constants and invariant ones."""
    ops, fixed, _ = invariant_instructions(fun, invariant_inputs)
    return sum(1 for op, f in zip(ops, fixed)
               if not f and op not in ("INPUT", "OUTPUT", "CONST"))


def hoisted_source(fun: ca.Function, name: str, invariant_inputs, invariant_entries=(),
                   width: int = 1) -> tuple[str, int]:
    """:func:`function_source` split in two: what does not change from call to call, and the rest.

    Of the inputs, those in ``invariant_inputs`` (indices) and the entries
    ``invariant_entries`` (pairs ``(input, entry)``) are the same at every call of a loop: a
    run's constant inputs, and the entries of its carried state that every step passes
    through unchanged (:func:`passthrough_entries`). Every instruction whose operands all
    derive from those (and from constants) is *invariant*. The source defines

        static inline void name_invariant(const double* const* restrict arg, double* restrict c)
        static inline void name(const double* const* restrict arg, const double* restrict c,
                                double* const* restrict res)

    ``name_invariant`` runs the invariant instructions, once per loop, and keeps in ``c`` the
    values the others read; ``name`` runs every other instruction and reads those values from
    ``c``. The statements are those of :func:`function_source`, each run once, in the same
    order and with the same operands, so the results are the same bits; the invariant part is
    only no longer repeated at every call. Returns ``(source, size of c)`` (``c`` holds
    ``vd`` for ``width > 1``).
    """
    _check(fun)
    vector = width > 1
    kind = "vd" if vector else "double"
    n = fun.n_instructions()
    ops, fixed, reads = invariant_instructions(fun, invariant_inputs, invariant_entries)
    # invariant values (constants excepted: they stay literals) that the rest reads
    kept = {}
    for k in range(n):
        if not fixed[k]:
            for j in reads[k]:
                if fixed[j] and ops[j] != "CONST" and j not in kept:
                    kept[j] = len(kept)
    pre = [f"static inline void {name}_invariant(const double* const* restrict arg, "
           f"{kind}* restrict c) {{"]
    body = [f"static inline void {name}(const double* const* restrict arg, "
            f"const {kind}* restrict c, double* const* restrict res) {{"]
    work = fun.sz_w()
    if work:
        declare = f"  {kind} " + ", ".join(f"w{i}" for i in range(work)) + ";"
        pre.append(declare)
        body.append(declare)
    for k in range(n):
        op, ins, outs = ops[k], fun.instruction_input(k), fun.instruction_output(k)
        if op == "OUTPUT":
            j = reads[k][0]
            value = f"c[{kept[j]}]" if j in kept else f"w{ins[0]}"
            body.append(f"  V_STORE(res[{outs[0]}] + {outs[1]} * V_W, {value});" if vector
                        else f"  res[{outs[0]}][{outs[1]}] = {value};")
            continue
        if op == "INPUT":
            statement = f"  w{outs[0]} = {_input(ins, vector)};"
        else:
            sources = dict(zip([i for i in ins if i >= 0], reads[k]))
            statement = _statement(fun, k, op, lambda i: (f"c[{kept[sources[i]]}]"
                                                          if sources[i] in kept else f"w{i}"),
                                   vector)
        if fixed[k]:
            pre.append(statement)
            if k in kept:
                pre.append(f"  c[{kept[k]}] = w{outs[0]};")
            if op == "CONST":
                body.append(statement)
        else:
            body.append(statement)
    pre.append("}")
    body.append("}")
    return "\n".join(pre) + "\n" + "\n".join(body) + "\n", len(kept)
