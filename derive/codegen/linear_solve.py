"""Solve ``M X = B`` for a symmetric positive definite ``M`` by an LDL^T factorisation,
written out in CasADi SX.

``M = L D L^T`` with unit lower-triangular ``L`` and diagonal ``D`` (no square roots):

    D_j = M_jj - sum_{k<j} L_jk^2 D_k,   L_ij = (M_ij - sum_{k<j} L_ik L_jk D_k) / D_j,

then ``L Y = B``, ``Z = D^-1 Y``, ``L^T X = Z``. For n = 7 this takes about 390
instructions for one right-hand side against about 1,000 for ``casadi.solve``'s
symbolic QR; one factorisation serves every right-hand side (f, A and B).
"""
from __future__ import annotations

import casadi as ca

__all__ = ["LDLT"]


class LDLT:
    """The factorisation of the symmetric positive definite SX matrix ``M`` (n, n)."""

    def __init__(self, M: ca.SX):
        n = M.shape[0]
        self.n = n
        L = [[None] * n for _ in range(n)]
        D = [None] * n
        for j in range(n):
            LD = [L[j][k] * D[k] for k in range(j)]
            D[j] = M[j, j] - sum((LD[k] * L[j][k] for k in range(j)), ca.SX(0))
            for i in range(j + 1, n):
                L[i][j] = (M[i, j] - sum((L[i][k] * LD[k] for k in range(j)), ca.SX(0))) / D[j]
        self._L, self._D = L, D

    def solve(self, B: ca.SX) -> ca.SX:
        """``X = M^-1 B`` for ``B`` (n, m)."""
        n, L = self.n, self._L
        columns = []
        for c in range(B.shape[1]):
            y = []
            for i in range(n):
                y.append(B[i, c] - sum((L[i][k] * y[k] for k in range(i)), ca.SX(0)))
            x = [None] * n
            for i in reversed(range(n)):
                x[i] = y[i] / self._D[i] - sum((L[k][i] * x[k] for k in range(i + 1, n)), ca.SX(0))
            columns.append(ca.vertcat(*x))
        return ca.horzcat(*columns)
