"""A model function's arithmetic regrouped so that what depends on its parameters alone
separates from what changes at every step (the loop option ``LoopOptions.regroup``).

The generated model is written as SymPy expanded it: sums of products of parameters and
state terms, ``M_11 = l1^2 m1/3 + l1^2 m2 + ... + l1 l2 m2 cos q2 + 2 l1 l2 mp cos q2``, and
a solve that divides by the same determinant three times. :func:`collected` rewrites such a
function ``F(v, p)`` as polynomials in its *atoms* (the entries of ``v`` and every
non-polynomial value: ``cos q2``, ``1 / det``, ...) with coefficients in ``p`` alone:

    M_11 = k_0(p) + k_1(p) cos q2,

and quotients by one divisor add up over it (``(M_22 r_1 - M_12 r_2) / det``: one division per
output of the solve, where the expression had one per entry of ``M^-1``), so that the
coefficients are invariant over a run (the compiled loop computes them once per call,
:func:`~sim.engine.backends.codegen.hoisted_source`) and a step evaluates only the short sums
over atoms. It is the same mathematics with the operations regrouped, so the
results equal the function's to rounding, not bit for bit.

A product is distributed only when one factor is a single term (a coefficient times a
monomial) and the other a short sum, so no sum grows beyond the terms the expression already
has and none is evaluated once per coefficient; any other product, and any non-polynomial
operation, is formed from its operands as they are (a new atom). Sums are written with the
atoms most of their terms share factored out (a multivariate Horner form).

Whether that pays depends on how the model was written, so the engine regroups by default
only where :func:`regroup_pays`: on the planar arms' expanded models a step evaluates about
as many operations regrouped (59 against 59 for ``arm2``, 338 against 308 for ``arm3``) with
fewer divisions (2 of 3, 3 of 9); a URDF chain's LDL^T solve, distributed over its atoms,
would evaluate 3-10 times the operations (the paper's arm from its URDF, UR5, Panda).
``python -m bench.regroup`` times both forms on such models.
"""
from __future__ import annotations

import warnings
from functools import lru_cache

import casadi as ca

from sim.engine.backends.codegen import varying_operations

__all__ = ["collected", "regroup_pays", "REGROUP_GROWTH"]

#: :func:`regroup_pays`'s bound: the regrouped function may evaluate this many times the
#: operations per call of the function as derived. Far from both kinds of model (1.0-1.1 on
#: the planar arms, 3.3-10.5 on URDF chains), so no model tried sits near it.
REGROUP_GROWTH = 1.5

_OP = {getattr(ca, name): name[3:] for name in dir(ca) if name.startswith("OP_")}
#: A sum of more terms than this, scaled by a coefficient, is formed once and then scaled
#: (distributed, its terms would be evaluated again for every coefficient it is scaled by).
_SCALED_TERMS = 2


class _Poly:
    """``(sum_m coef_m * prod_(a, e) in m atom_a^e) / den``: ``terms`` maps a monomial (a
    sorted tuple of ``(atom index, power)``) to its coefficient (an SX of the invariant
    inputs); ``den`` is None or the index of a divisor (:attr:`_Collector.divisors`)."""

    __slots__ = ("terms", "den")

    def __init__(self, terms: dict, den: int | None = None):
        self.terms = {m: c for m, c in terms.items() if not (c.is_constant() and c.is_zero())}
        self.den = den

    @property
    def scalar(self) -> bool:
        """One term, a coefficient alone (over a divisor or not)."""
        return len(self.terms) == 1 and () in self.terms

    @property
    def invariant(self) -> bool:
        return self.den is None and all(m == () for m in self.terms)

    def coefficient(self) -> ca.SX:
        return self.terms.get((), ca.SX(0))


def _monomial_product(a: tuple, b: tuple) -> tuple:
    powers = dict(a)
    for atom, e in b:
        powers[atom] = powers.get(atom, 0) + e
    return tuple(sorted(powers.items()))


class _OverBudget(Exception):
    """The regrouped function would evaluate more additions per call than its budget."""


class _Collector:
    """The atoms and divisors of one function being regrouped. ``additions`` counts the
    additions per call of every sum written so far (a sum of T terms needs T - 1, however it
    is factored, and each has a term that changes from call to call): a lower bound of the
    regrouped function's operations per call (about a third of them on the arms tried); past
    ``budget`` the collection stops."""

    def __init__(self, budget: float | None = None):
        self.atoms: list[ca.SX] = []
        self.divisors: list[ca.SX] = []
        self._divisor_of: dict[int, int] = {}
        self.additions, self.budget = 0, budget

    def atom(self, value: ca.SX) -> _Poly:
        self.atoms.append(value)
        return _Poly({((len(self.atoms) - 1, 1),): ca.SX(1)})

    def materialise(self, value: _Poly) -> ca.SX:
        """The SX of ``value`` (:meth:`_sum`) over its divisor."""
        self.additions += max(len(value.terms) - 1, 0)
        if self.budget is not None and self.additions > self.budget:
            raise _OverBudget
        out = self._sum(value.terms)
        return out if value.den is None else out / self.divisors[value.den]

    def _sum(self, terms: dict) -> ca.SX:
        """``sum_m coef_m m`` with the atom that most terms share factored out, again and
        again (a multivariate Horner form): ``k1 x2 x3 s2 + k2 x3^2 s2 = s2 x3 (k1 x2 + k2
        x3)``; the terms without it first, in order of degree, then atoms."""
        count: dict[int, int] = {}
        for monomial in terms:
            for atom, _ in monomial:
                count[atom] = count.get(atom, 0) + 1
        shared = max(sorted(count), key=lambda a: count[a], default=None)
        if shared is None or count[shared] < 2:
            out = None
            for monomial in sorted(terms, key=lambda m: (sum(e for _, e in m), m)):
                term = terms[monomial]
                for atom, e in monomial:
                    for _ in range(e):
                        term = term * self.atoms[atom]
                out = term if out is None else out + term
            return ca.SX(0) if out is None else out
        rest, quotient = {}, {}
        for monomial, c in terms.items():
            powers = dict(monomial)
            if shared in powers:
                powers[shared] -= 1
                quotient[tuple(sorted((a, e) for a, e in powers.items() if e))] = c
            else:
                rest[monomial] = c
        factored = self._sum(quotient) * self.atoms[shared]
        return factored if not rest else self._sum(rest) + factored

    def whole(self, value: _Poly) -> _Poly:
        """``value`` without a divisor (an atom if it had one)."""
        return value if value.den is None else self.atom(self.materialise(value))

    def add(self, a: _Poly, b: _Poly, sign: float = 1.0) -> _Poly:
        if a.den != b.den:
            a, b = self.whole(a), self.whole(b)
        terms = dict(a.terms)
        for m, c in b.terms.items():
            c = c if sign > 0 else -c
            terms[m] = terms[m] + c if m in terms else c
        return _Poly(terms, a.den)

    def scale(self, a: _Poly, k: ca.SX) -> _Poly:
        return _Poly({m: k * c for m, c in a.terms.items()}, a.den)

    def mul(self, a: _Poly, b: _Poly) -> _Poly:
        if a.den is not None and b.den is not None:
            a, b = self.whole(a), self.whole(b)
        den = a.den if a.den is not None else b.den
        if b.scalar:
            a, b = b, a
        if a.scalar and len(b.terms) > _SCALED_TERMS:  # a long sum scaled: formed once
            b = _Poly(self.atom(self.materialise(_Poly(b.terms))).terms, b.den)
        if len(a.terms) == 1 or len(b.terms) == 1:
            terms: dict = {}
            for ma, ca_ in a.terms.items():
                for mb, cb in b.terms.items():
                    m = _monomial_product(ma, mb)
                    terms[m] = terms[m] + ca_ * cb if m in terms else ca_ * cb
            return _Poly(terms, den)
        product = self.atom(self.materialise(_Poly(a.terms)) * self.materialise(_Poly(b.terms)))
        return _Poly(product.terms, den)

    def divide(self, a: _Poly, b: _Poly, key: int) -> _Poly:
        """``a / b``; one divisor per instruction ``key`` that computed ``b``, so that the
        quotients by it add up over it (one division where the expression had several)."""
        if b.invariant:
            return self.scale(a, 1 / b.coefficient())
        a, b = self.whole(a), self.whole(b)
        if key not in self._divisor_of:
            self.divisors.append(self.materialise(b))
            self._divisor_of[key] = len(self.divisors) - 1
        return _Poly(a.terms, self._divisor_of[key])


def regroup_pays(fun: ca.Function, invariant) -> bool:
    """Whether :func:`collected` is the engine's default for ``fun``: ``fun`` is an SX
    function with inputs named ``invariant`` and its regrouped form evaluates at most
    :data:`REGROUP_GROWTH` times the operations per call
    (:func:`~sim.engine.backends.codegen.varying_operations`, the parts that depend on
    ``invariant`` alone hoisted out of the loop in both). Decided once per process and
    function; the collection stops as soon as its additions alone pass that bound (a URDF
    chain's part way, so that deciding costs it less), and a collector that fails leaves the
    function as derived, with a warning."""
    invariant = tuple(invariant)
    if not fun.is_a("SXFunction") or not set(invariant) <= set(fun.name_in()):
        return False
    try:
        return _verdict(fun.serialize(), invariant)[1]
    except Exception as exc:  # noqa: BLE001 - an optimisation must not stop the run
        warnings.warn(f"regrouping {fun.name()} failed ({type(exc).__name__}: {exc}); "
                      "the loop runs it as derived", RuntimeWarning, stacklevel=2)
        return False


def collected(fun: ca.Function, invariant) -> ca.Function:
    """``fun`` (an SX function) with its arithmetic regrouped as the module docstring says;
    the inputs named in ``invariant`` are the parameters (the coefficients' inputs). Same
    inputs, outputs and names; dense outputs. Where it pays, built once per process and
    function (:func:`regroup_pays`)."""
    if not fun.is_a("SXFunction"):
        raise TypeError(f"{fun.name()} is not an SX function")
    invariant = tuple(invariant)
    out = _verdict(fun.serialize(), invariant)[0]
    return _collect(fun, invariant) if out is None else out


@lru_cache(maxsize=32)
def _verdict(serialized: str, invariant: tuple[str, ...]) -> tuple[ca.Function | None, bool]:
    """``(collected function or None, whether it pays)`` of the function ``serialized``;
    the function is kept only where it pays (the engine then uses it)."""
    fun = ca.Function.deserialize(serialized)
    fixed = [fun.index_in(name) for name in invariant]
    bound = REGROUP_GROWTH * varying_operations(fun, fixed)
    try:
        out = _collect(fun, invariant, budget=bound)
    except _OverBudget:
        return None, False
    pays = varying_operations(out, fixed) <= bound
    return (out if pays else None), pays


def _collect(fun: ca.Function, invariant: tuple[str, ...],
             budget: float | None = None) -> ca.Function:
    symbols = [ca.SX.sym(fun.name_in(i), fun.sparsity_in(i)) for i in range(fun.n_in())]
    fixed = {fun.index_in(name) for name in invariant}
    col = _Collector(budget)
    inputs = []
    for i, s in enumerate(symbols):
        nz = s.nonzeros()
        inputs.append([_Poly({(): e}) if i in fixed else col.atom(e) for e in nz])
    outputs = [[ca.SX(0)] * fun.sparsity_out(j).nnz() for j in range(fun.n_out())]
    work: dict[int, _Poly] = {}
    defined: dict[int, int] = {}   # work variable -> instruction that last wrote it
    for k in range(fun.n_instructions()):
        op = _OP[fun.instruction_id(k)]
        ins, outs = fun.instruction_input(k), fun.instruction_output(k)
        if op == "OUTPUT":
            outputs[outs[0]][outs[1]] = col.materialise(work[ins[0]])
            continue
        if op == "INPUT":
            value = inputs[ins[0]][ins[1]]
        elif op == "CONST":
            value = _Poly({(): ca.SX(fun.instruction_constant(k))})
        else:
            args = [work[i] for i in ins if i >= 0]
            sources = [defined[i] for i in ins if i >= 0]
            value = _apply(col, op, fun.instruction_id(k), args, sources)
        work[outs[0]] = value
        defined[outs[0]] = k
    results = []
    for j in range(fun.n_out()):
        out = ca.SX(fun.sparsity_out(j))
        for e, value in enumerate(outputs[j]):
            out.nz[e] = value
        results.append(ca.densify(out))
    return ca.Function(fun.name(), symbols, results, fun.name_in(), fun.name_out())


def _apply(col: _Collector, op: str, code: int, args: list, sources: list) -> _Poly:
    """Instruction ``op`` on the polynomials ``args`` (``sources``: their instructions)."""
    if all(a.invariant for a in args):
        values = [a.coefficient() for a in args]
        return _Poly({(): ca.SX.unary(code, values[0]) if len(values) == 1
                      else ca.SX.binary(code, values[0], values[1])})
    if op == "ADD":
        return col.add(args[0], args[1])
    if op == "SUB":
        return col.add(args[0], args[1], -1.0)
    if op == "NEG":
        return col.scale(args[0], ca.SX(-1))
    if op == "TWICE":
        return col.scale(args[0], ca.SX(2))
    if op == "MUL":
        return col.mul(args[0], args[1])
    if op == "SQ":
        whole = col.whole(args[0])
        return col.mul(whole, whole)
    if op == "DIV":
        return col.divide(args[0], args[1], sources[1])
    if op == "INV":
        return col.divide(_Poly({(): ca.SX(1)}), args[0], sources[0])
    values = [col.materialise(a) for a in args]
    return col.atom(ca.SX.unary(code, values[0]) if len(values) == 1
                    else ca.SX.binary(code, values[0], values[1]))
