"""Translate SymPy expressions into CasADi SX graphs, sharing repeated subtrees."""
from __future__ import annotations

import casadi as ca
import sympy as sp

from armctl.base.interrupts import raise_if_interrupted

__all__ = ["SympyToCasadi", "SortKey", "sort_key"]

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
    Arguments of sums and products are visited in SymPy's canonical sort order
    (``sympy.default_sort_key``, computed by :func:`sort_key`), so the SX graph, and hence
    the generated code, does not depend on Python's hash seed.
    """

    def __init__(self, symbols: dict[sp.Symbol, ca.SX]):
        self._cache: dict[sp.Basic, ca.SX] = dict(symbols)
        self._keys: dict[sp.Basic, tuple] = {}

    def _key(self, expr: sp.Basic) -> tuple:
        key = self._keys.get(expr)
        if key is None:
            key = self._keys[expr] = sort_key(expr, self._key)
        return key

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
        if expr.is_Add:
            args = sorted(expr.args, key=self._key)
            out = self(args[0])
            for a in args[1:]:
                out = out + self(a)
            return out
        if expr.is_Mul:
            args = sorted(expr.args, key=self._key)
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


_ONE_KEY = sp.S.One.sort_key()


class SortKey:
    """``sympy.default_sort_key`` of one expression, ordered as that tuple, but computed
    only as far as a comparison needs (:func:`sort_key`).

    The key is ``(head, *rest)``. Two keys whose heads differ compare as their heads, which
    are cheap (the class key of a sum, a product, a symbol); only keys with equal heads
    compute their rests, and a product's rest holds the keys of its factors as
    :class:`SortKey` again, so a sum among them is keyed (SymPy's costliest key,
    ``as_ordered_terms``) only when it meets another sum there. Against a plain tuple (a
    key SymPy computed, such as the one of a power of a product) it compares as
    :meth:`value`.
    """

    __slots__ = ("head", "_rest", "_expr", "_key_of")

    def __init__(self, head: tuple, rest: tuple | None = None, expr=None, key_of=None):
        self.head, self._rest, self._expr, self._key_of = head, rest, expr, key_of

    def rest(self) -> tuple:
        """The key after its head (computed on first use)."""
        if self._rest is None:
            self._rest = _rest(self._expr, self._key_of)
            self._expr = self._key_of = None
        return self._rest

    def __eq__(self, other) -> bool:
        if isinstance(other, SortKey):
            return self is other or (self.head == other.head and self.rest() == other.rest())
        return self.value() == other  # SymPy's own key, met inside one of its keys

    def __lt__(self, other) -> bool:
        if not isinstance(other, SortKey):
            return self.value() < other
        if self.head != other.head:
            return self.head < other.head
        return self.rest() < other.rest()

    def __gt__(self, other) -> bool:
        if not isinstance(other, SortKey):
            return self.value() > other
        return other < self

    __hash__ = None

    def value(self) -> tuple:
        """The whole key as SymPy's tuple."""
        return (self.head, *_value(self.rest()))


class _Terms:
    """The ``(k, keys of the k terms)`` of a sum's key, SymPy's tuple, compared by ``k``
    first: the terms' order (``as_ordered_terms``) is computed only for sums of as many
    terms."""

    __slots__ = ("count", "_expr", "_value")

    def __init__(self, expr):
        self.count, self._expr, self._value = len(expr.args), expr, None

    def value(self) -> tuple:
        if self._value is None:
            terms = self._expr.as_ordered_terms()
            self._value = (len(terms), tuple(sp.default_sort_key(t) for t in terms))
            self._expr = None
        return self._value

    def __eq__(self, other) -> bool:
        if isinstance(other, _Terms):
            return self is other or (self.count == other.count and self.value() == other.value())
        return self.value() == other

    def __lt__(self, other) -> bool:
        if isinstance(other, _Terms) and self.count != other.count:
            return self.count < other.count
        return self.value() < (other.value() if isinstance(other, _Terms) else other)

    def __gt__(self, other) -> bool:
        if isinstance(other, _Terms):
            return other < self
        return self.value() > other

    __hash__ = None


def _value(part):
    if isinstance(part, (SortKey, _Terms)):
        return part.value()
    if isinstance(part, tuple):
        return tuple(_value(p) for p in part)
    return part


def _product(expr):
    """``(coefficient, factors)`` of a product SymPy keys by its factors (module function
    :func:`sort_key`), or None."""
    if type(expr) is not sp.Mul or expr.is_commutative is not True:  # all factors commute
        return None
    args = expr.args
    coeff, factors = (args[0], args[1:]) if args[0].is_Number else (sp.S.One, args)
    if len(factors) >= 2 and not any(f.is_Number for f in factors):
        return coeff, factors
    return None


def _rest(expr, key_of) -> tuple:
    product = _product(expr)
    if product is not None:
        coeff, factors = product
        keys = tuple(sorted(key_of(f) for f in factors))
        return (len(keys), keys), _ONE_KEY, coeff
    if type(expr) is sp.Add:  # a sum is its own coefficient-free term: (1, sum)
        return _Terms(expr), _ONE_KEY, sp.S.One
    return sp.default_sort_key(expr)[1:]


def sort_key(expr: sp.Basic, key_of=None) -> SortKey:
    """``sympy.default_sort_key(expr)`` as a :class:`SortKey`: the same order, computed
    faster for the nodes most of a derivation is made of; ``key_of(arg)`` gives the key of a
    factor (default this function; a memo of it saves recomputing shared factors).

    SymPy's key of a symbol ``x`` is ``(class_key, (1, ("x",)), key(1), 1)``, of a power
    ``x**e`` with a number ``e`` the same with ``key(e)`` for ``key(1)``, and of either
    times a number ``c`` the same with ``c`` for the last 1; of a product
    ``c f1 ... fk`` (``c`` the numeric coefficient, 1 if none, ``k >= 2`` commutative
    factors) it is ``(Mul.class_key, (k, sorted keys of the f), key(1), c)``, the factors
    being sorted by their keys (``Expr.sort_key``, ``Mul.as_ordered_factors``); of a sum its
    head is ``Add.class_key`` (a sum has no numeric coefficient as a product). SymPy
    computes a product's key through ``as_coeff_Mul`` and ``args_cnc``, building a new
    product each time, a sum's through ``as_ordered_terms``, and its cache holds only the
    last 1000 keys, so a large model's keys were most of its translation time. Every other
    node (other powers, functions, numbers, dummies, a product of fewer than two factors or
    with non-commutative ones), and the rest of a sum's key, is SymPy's own
    ``sympy.default_sort_key``. ``tests/test_derive_speed.py`` checks the two agree.
    """
    cls = type(expr)
    coeff, factor = sp.S.One, expr
    if cls is sp.Mul and len(expr.args) == 2 and expr.args[0].is_Number:
        coeff, factor = expr.args  # a number times one factor: keyed as the factor, with c
    if type(factor) is sp.Symbol:
        return SortKey(sp.Symbol.class_key(), ((1, (factor.name,)), _ONE_KEY, coeff))
    if type(factor) is sp.Pow and type(factor.base) is sp.Symbol and factor.exp.is_Number:
        return SortKey(sp.Symbol.class_key(), ((1, (factor.base.name,)), factor.exp.sort_key(),
                                               coeff))
    if _product(expr) is not None:
        return SortKey(sp.Mul.class_key(), expr=expr, key_of=key_of or sort_key)
    if cls is sp.Add:
        return SortKey(sp.Add.class_key(), expr=expr, key_of=key_of or sort_key)
    key = sp.default_sort_key(expr)
    return SortKey(key[0], key[1:])
