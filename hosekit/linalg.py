"""Small dense linear algebra in a fixed order of operations, the same on every CPU.

NumPy's ``@``, ``np.linalg.solve`` and ``np.linalg.inv`` call OpenBLAS and LAPACK, which pick
their kernels by the CPU they run on (Haswell's, SkylakeX's, Zen's, ...). The kernels sum in
different orders and some fuse multiply-adds, so the same product can differ in its last bit
from one host to another. In a training run such a bit decides, sooner or later, a failed move
or a tie between two actions, and the run's outputs differ after that: with BLAS, the
physical reading's ``data/`` and ``figures/`` differ in 13 files between an AVX2 host and an
AVX-512 one. The simulation path (laying, constraints, spline evaluation and interpolation,
the mass matrix) therefore uses these loops instead: plain sequential sums, no BLAS, compiled by
numba without ``fastmath`` (so no reassociation and no fused multiply-adds).

``tests/test_linalg.py`` runs a training workload under several OpenBLAS kernels
(``OPENBLAS_CORETYPE``) and checks that the results are identical to the bit.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True)
def matmul_into(a, b, out):
    """``out = a @ b`` for 2-D ``a`` (m, k) and ``b`` (k, n): each entry summed over k in order
    (the kernel behind :func:`matmul`, for callers that keep ``out``)."""
    for i in range(a.shape[0]):
        for j in range(b.shape[1]):
            acc = 0.0
            for k in range(a.shape[1]):
                acc += a[i, k] * b[k, j]
            out[i, j] = acc


@njit(cache=True)
def lu_solve(a, b):
    """Solve ``a x = b`` in place (``b`` (n, m) becomes x) by Gaussian elimination with partial
    pivoting; ``a`` is overwritten. Returns False if ``a`` is singular. The GEDS Newton solve
    uses it too (:mod:`hosekit.geds.dynamics`)."""
    n = a.shape[0]
    m = b.shape[1]
    for k in range(n):
        piv = k
        best = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > best:
                best = abs(a[i, k])
                piv = i
        if best == 0.0:
            return False
        if piv != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[piv, j]
                a[piv, j] = tmp
            for j in range(m):
                tmp = b[k, j]
                b[k, j] = b[piv, j]
                b[piv, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            factor = a[i, k] * inv
            if factor != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= factor * a[k, j]
                for j in range(m):
                    b[i, j] -= factor * b[k, j]
    for j in range(m):
        for k in range(n - 1, -1, -1):
            acc = b[k, j]
            for s in range(k + 1, n):
                acc -= a[k, s] * b[s, j]
            b[k, j] = acc / a[k, k]
    return True


def matmul(a, b) -> np.ndarray:
    """``a @ b`` for 1-D or 2-D float arrays, with NumPy's shapes, in a fixed order."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a.ndim not in (1, 2) or b.ndim not in (1, 2):
        raise ValueError(f"matmul takes 1-D or 2-D arrays, got shapes {a.shape} and {b.shape}")
    a2 = a.reshape(1, -1) if a.ndim == 1 else a
    b2 = b.reshape(-1, 1) if b.ndim == 1 else b
    if a2.shape[1] != b2.shape[0]:
        raise ValueError(f"matmul: shapes {a.shape} and {b.shape} do not align")
    out = np.empty((a2.shape[0], b2.shape[1]))
    matmul_into(a2, b2, out)
    if a.ndim == 1 and b.ndim == 1:
        return out[0, 0]
    if a.ndim == 1:
        return out[0]
    if b.ndim == 1:
        return out[:, 0]
    return out


def solve(a, b) -> np.ndarray:
    """``np.linalg.solve(a, b)`` for a square ``a`` and a 1-D or 2-D ``b``, in a fixed order.

    Raises ``np.linalg.LinAlgError`` if ``a`` is singular.
    """
    a = np.array(a, dtype=float)
    x = np.array(b, dtype=float)
    if a.ndim != 2 or a.shape[0] != a.shape[1] or x.shape[0] != a.shape[0] or x.ndim > 2:
        raise ValueError(f"solve takes a square matrix and a matching right-hand side, got "
                         f"shapes {a.shape} and {x.shape}")
    rhs = x.reshape(x.shape[0], -1)
    if not lu_solve(a, rhs):
        raise np.linalg.LinAlgError("solve: singular matrix")
    return rhs.reshape(x.shape)


def inv(a) -> np.ndarray:
    """``np.linalg.inv(a)`` in a fixed order (:func:`solve` with the identity)."""
    a = np.asarray(a, dtype=float)
    return solve(a, np.eye(a.shape[0]))


@njit(cache=True)
def _norm(v):
    acc = 0.0
    for i in range(v.shape[0]):
        acc += v[i] * v[i]
    return np.sqrt(acc)


def norm(v) -> float:
    """Euclidean length of a 1-D vector, summed in order: ``np.linalg.norm`` of a 1-D array calls
    BLAS's dot, whose SkylakeX kernel differs from Haswell's in the last bit even for two
    coordinates."""
    v = np.asarray(v, dtype=float)
    if v.ndim != 1:
        raise ValueError(f"norm takes a 1-D vector, got shape {v.shape}")
    return float(_norm(v))
