"""A straight-line SymPy program: common subexpressions named as they are formed.

Recursive robot dynamics written as nested SymPy expressions swell: every link
repeats its parents' terms, and SymPy distributes numbers over sums
(``2 (a + b) -> 2a + 2b``), so the trees grow far faster than the algorithm.
SymPyBotics' answer, kept here, is to name each intermediate quantity: ``let``
records ``w_k = expr`` and returns the symbol ``w_k``, so each step refers to its
inputs by name and the program's length grows like the recursion itself (linearly
in the number of links for Newton-Euler). Numbers and symbols are never named, so
structural zeros stay zeros.

3-vectors are tuples of three SymPy expressions; 3x3 matrices are tuples of rows.
"""
from __future__ import annotations

import numbers

import sympy as sp

__all__ = ["Tape", "const", "cross", "dot", "add", "sub", "scale", "matvec", "matmul",
           "transpose", "ZERO3"]

ZERO3 = (sp.S.Zero, sp.S.Zero, sp.S.Zero)


def const(value) -> sp.Expr:
    """A SymPy constant for ``value``: exact 0, 1 and -1, otherwise a Float.

    SymPy expressions pass through (so a chain may also carry symbols).
    """
    if isinstance(value, sp.Basic):
        return value
    if isinstance(value, numbers.Real):
        value = float(value)
        if value in (0.0, 1.0, -1.0):
            return sp.Integer(int(value))
        return sp.Float(value)
    raise TypeError(f"not a number: {value!r}")


class Tape:
    """Assignments ``symbol = expression`` in evaluation order.

    Attributes
    ----------
    assignments : list of (sympy.Symbol, sympy.Expr)
        Each expression uses inputs and earlier symbols only.
    """

    def __init__(self, prefix: str = "w"):
        self.prefix = prefix
        self.assignments: list[tuple[sp.Symbol, sp.Expr]] = []

    def let(self, expr) -> sp.Expr:
        """Name ``expr`` (unless it is a number, a symbol or its negation) and return the name."""
        expr = sp.sympify(expr)
        if expr.is_Atom or (expr.is_Mul and len(expr.args) == 2 and expr.args[0] == -1
                            and expr.args[1].is_Atom):
            return expr
        symbol = sp.Symbol(f"{self.prefix}{len(self.assignments)}", real=True)
        self.assignments.append((symbol, expr))
        return symbol

    def vec(self, v) -> tuple:
        """:meth:`let` on every entry of a vector."""
        return tuple(self.let(e) for e in v)

    def mat(self, A) -> tuple:
        """:meth:`let` on every entry of a matrix (tuple of rows)."""
        return tuple(self.vec(row) for row in A)

    def expand(self, expr):
        """``expr`` with every named symbol replaced by its definition (small models only)."""
        values = {}
        for symbol, definition in self.assignments:
            values[symbol] = definition.xreplace(values)
        if isinstance(expr, sp.MatrixBase):
            return expr.applyfunc(lambda e: sp.sympify(e).xreplace(values))
        return sp.sympify(expr).xreplace(values)


def cross(a, b) -> tuple:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def dot(a, b) -> sp.Expr:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def add(*vs) -> tuple:
    return tuple(sum(parts, sp.S.Zero) for parts in zip(*vs))


def sub(a, b) -> tuple:
    return tuple(x - y for x, y in zip(a, b))


def scale(s, a) -> tuple:
    return tuple(s * x for x in a)


def matvec(A, v) -> tuple:
    return tuple(dot(row, v) for row in A)


def transpose(A) -> tuple:
    return tuple(zip(*A))


def matmul(A, B) -> tuple:
    Bt = transpose(B)
    return tuple(tuple(dot(row, col) for col in Bt) for row in A)
