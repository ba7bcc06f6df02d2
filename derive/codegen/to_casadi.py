"""Translate SymPy expressions into CasADi SX graphs, sharing repeated subtrees."""
from __future__ import annotations

import casadi as ca
import sympy as sp

from armctl.base.interrupts import raise_if_interrupted

__all__ = ["SympyToCasadi"]

_FUNCTIONS = {sp.sin: ca.sin, sp.cos: ca.cos, sp.tan: ca.tan, sp.exp: ca.exp,
              sp.log: ca.log, sp.sqrt: ca.sqrt, sp.sign: ca.sign}


class SympyToCasadi:
    """Memoised translator: each distinct SymPy node becomes one SX node.

    Parameters
    ----------
    symbols : dict
        Maps every free SymPy symbol to the SX it stands for.

    Notes
    -----
    Arguments of sums and products are visited in SymPy's canonical sort order,
    so the SX graph, and hence the generated code, does not depend on Python's
    hash seed.
    """

    def __init__(self, symbols: dict[sp.Symbol, ca.SX]):
        self._cache: dict[sp.Basic, ca.SX] = dict(symbols)

    def bind(self, symbol: sp.Symbol, value: ca.SX) -> None:
        """Let ``symbol`` stand for ``value`` from now on (a named intermediate)."""
        self._cache[symbol] = value

    def __call__(self, expr) -> ca.SX:
        if isinstance(expr, sp.MatrixBase):
            rows, cols = expr.shape
            out = ca.SX(rows, cols)
            for i in range(rows):
                for j in range(cols):
                    out[i, j] = self(expr[i, j])
            return out
        expr = sp.sympify(expr)
        hit = self._cache.get(expr)
        if hit is not None:
            return hit
        raise_if_interrupted()  # a signal that CasADi's wrappers swallowed still ends derive
        out = self._convert(expr)
        self._cache[expr] = out
        return out

    def _convert(self, expr: sp.Basic) -> ca.SX:
        if expr.is_Number:
            return ca.SX(float(expr))
        if expr.is_Symbol:
            raise KeyError(f"no CasADi symbol given for SymPy symbol {expr}")
        args = sorted(expr.args, key=sp.default_sort_key)
        if expr.is_Add:
            out = self(args[0])
            for a in args[1:]:
                out = out + self(a)
            return out
        if expr.is_Mul:
            out = self(args[0])
            for a in args[1:]:
                out = out * self(a)
            return out
        if expr.is_Pow:
            base, exponent = expr.args
            if exponent == 2:
                b = self(base)
                return b * b
            if exponent == -1:
                return 1 / self(base)
            return self(base) ** self(exponent)
        func = _FUNCTIONS.get(expr.func)
        if func is not None:
            return func(self(expr.args[0]))
        raise NotImplementedError(f"cannot translate {expr.func.__name__} ({expr}) to CasADi")
