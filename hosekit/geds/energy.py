"""Potential energy of the planar GEDS hose and its exact derivatives (thesis eq. 2.5–2.11, 2.17).

With ``u`` the rest arc length, ``a = q'(u)`` and ``b = q''(u)``, the strains of a planar
Kirchhoff–Cosserat rod are

- stretching ``eps_s = |a| - 1`` (eq. 2.6–2.8 per unit length), and
- bending ``eps_b = (a x b) / |a|^2 = d(theta)/du``, the rate of turn of the tangent angle,

and ``U = 1/2 int (eps - eps0)^T H (eps - eps0) du`` with ``H = diag(E A, E I)`` (eq. 2.9–2.11).

Twisting is left out: for a hose lying in the plane with an isotropic (circular) section, the
twist angle ``theta`` of the GEDS fourth coordinate does not couple to the centerline's in-plane
stretching and bending (no term of U mixes them and nothing applies a torque about the axis), so
``eps_t`` stays at its rest value and contributes neither energy nor force.

The integrals are computed by Gauss–Legendre quadrature on each knot span; the kernels take the
precomputed basis derivatives at the quadrature points (:class:`Quadrature`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from hosekit import linalg
from hosekit.bspline import DEGREE, basis_derivatives, find_span, gauss_points


@dataclass(frozen=True)
class Quadrature:
    """Basis derivatives at the Gauss points: ``q'(u_j) = sum_a d1[j, a] p[first[j] + a]``."""

    nodes: np.ndarray
    weights: np.ndarray
    first: np.ndarray
    d0: np.ndarray
    d1: np.ndarray
    d2: np.ndarray

    @classmethod
    def build(cls, knots: np.ndarray, n_quad: int) -> Quadrature:
        nodes, weights = gauss_points(knots, n_quad)
        n_control = len(knots) - DEGREE - 1
        first = np.empty(nodes.size, dtype=np.int64)
        ders = np.empty((nodes.size, 3, DEGREE + 1))
        values = np.empty((3, DEGREE + 1))
        for j, u in enumerate(nodes):
            span = find_span(knots, n_control, u)
            basis_derivatives(knots, span, u, 2, values)
            first[j] = span - DEGREE
            ders[j] = values
        return cls(nodes, weights, first, ders[:, 0].copy(), ders[:, 1].copy(), ders[:, 2].copy())


@njit(cache=True, inline="always")
def _weighted_density_hessian(w, ax, ay, bx, by, s, s2, c, e, r, tx, ty, k0, k1, k2, k3,
                              stretch_k, bend_k, exact):
    """The Hessian of the energy density in z = (a, b) at one Gauss point, times its weight
    ``w``: the ten entries ``(z00, z01, z02, z03, z11, z12, z13, z22, z23, z33)`` of the
    symmetric 4 x 4 matrix, from the quantities :func:`potential` computed there (``s = |a|``,
    ``c = a x b``, ``e = eps_s``, ``r = kappa - kappa0``, the tangent ``(tx, ty)`` and
    ``dkappa/dz = (k0 .. k3)``). Scalars in, scalars out (no array, so nothing to count
    references of), inlined into :func:`potential`."""
    # Hessian of the density in z = (a, b), symmetric 4 x 4, weighted by w. kappa is
    # linear in b, so its own Hessian has no b-b block (eq. 2.17 differentiated once more).
    eg = e if (exact or e > 0.0) else 0.0
    inv = 1.0 / s2
    inv2 = inv * inv
    inv3 = inv2 * inv
    rb = bend_k * r
    sa = stretch_k * eg / s
    h00 = stretch_k * tx * tx + sa * (1.0 - tx * tx) \
        + bend_k * k0 * k0 + rb * (-4.0 * by * ax * inv2 + 8.0 * c * ax * ax * inv3
                                   - 2.0 * c * inv2)
    h01 = stretch_k * tx * ty - sa * tx * ty \
        + bend_k * k0 * k1 + rb * (-2.0 * (by * ay - ax * bx) * inv2
                                   + 8.0 * c * ax * ay * inv3)
    h11 = stretch_k * ty * ty + sa * (1.0 - ty * ty) \
        + bend_k * k1 * k1 + rb * (4.0 * bx * ay * inv2 + 8.0 * c * ay * ay * inv3
                                   - 2.0 * c * inv2)
    h02 = bend_k * k0 * k2 + rb * (2.0 * ax * ay * inv2)
    h03 = bend_k * k0 * k3 + rb * (inv - 2.0 * ax * ax * inv2)
    h12 = bend_k * k1 * k2 + rb * (2.0 * ay * ay * inv2 - inv)
    h13 = bend_k * k1 * k3 + rb * (-2.0 * ax * ay * inv2)
    h22 = bend_k * k2 * k2
    h23 = bend_k * k2 * k3
    h33 = bend_k * k3 * k3
    # the weighted z-Hessian as scalars (symmetric: z01 stands for hz[0, 1] and hz[1, 0]),
    # and T_a = B_a^T hz (2 x 4) per point a below: no arrays, no heap allocation per call
    z00 = w * h00
    z01 = w * h01
    z02 = w * h02
    z03 = w * h03
    z11 = w * h11
    z12 = w * h12
    z13 = w * h13
    z22 = w * h22
    z23 = w * h23
    z33 = w * h33
    return z00, z01, z02, z03, z11, z12, z13, z22, z23, z33


@njit(cache=True)
def potential(p, first, d1, d2, weights, stretch_k, bend_k, kappa0, mode, grad, hess, parts,
              exact):
    """Energy ``U`` (returned), and into ``grad``/``hess`` (added) its derivatives.

    mode 0: energy only; 1: + gradient ``P = dU/dp`` (eq. 2.17); 2: + Hessian.
    ``parts`` receives (stretching energy, bending energy, max |eps_s|).
    ``exact=False`` keeps only the positive part of the axial strain in the geometric stiffness
    term, a standard projection that keeps Newton's matrix positive under compression; the
    energy and gradient are exact either way.
    """
    u_stretch = 0.0
    u_bend = 0.0
    max_strain = 0.0
    for j in range(first.shape[0]):
        f = first[j]
        ax = 0.0
        ay = 0.0
        bx = 0.0
        by = 0.0
        for a in range(4):
            ax += d1[j, a] * p[f + a, 0]
            ay += d1[j, a] * p[f + a, 1]
            bx += d2[j, a] * p[f + a, 0]
            by += d2[j, a] * p[f + a, 1]
        w = weights[j]
        s2 = ax * ax + ay * ay
        s = np.sqrt(s2)
        e = s - 1.0
        c = ax * by - ay * bx
        kappa = c / s2
        r = kappa - kappa0
        u_stretch += 0.5 * w * stretch_k * e * e
        u_bend += 0.5 * w * bend_k * r * r
        if abs(e) > max_strain:
            max_strain = abs(e)
        if mode == 0:
            continue
        # gradient of the density with respect to z = (ax, ay, bx, by)
        tx = ax / s
        ty = ay / s
        k0 = by / s2 - 2.0 * c * ax / (s2 * s2)
        k1 = -bx / s2 - 2.0 * c * ay / (s2 * s2)
        k2 = -ay / s2
        k3 = ax / s2
        g0 = stretch_k * e * tx + bend_k * r * k0
        g1 = stretch_k * e * ty + bend_k * r * k1
        g2 = bend_k * r * k2
        g3 = bend_k * r * k3
        for a in range(4):
            grad[2 * (f + a)] += w * (g0 * d1[j, a] + g2 * d2[j, a])
            grad[2 * (f + a) + 1] += w * (g1 * d1[j, a] + g3 * d2[j, a])
        if mode == 1:
            continue
        z00, z01, z02, z03, z11, z12, z13, z22, z23, z33 = _weighted_density_hessian(
            w, ax, ay, bx, by, s, s2, c, e, r, tx, ty, k0, k1, k2, k3, stretch_k, bend_k, exact)
        # H_p = B^T hz B with B = [d1_a I, d2_a I]: the upper blocks b >= a, mirrored
        for a in range(4):
            c1 = d1[j, a]
            c2 = d2[j, a]
            t00 = c1 * z00 + c2 * z02
            t01 = c1 * z01 + c2 * z12
            t02 = c1 * z02 + c2 * z22
            t03 = c1 * z03 + c2 * z23
            t10 = c1 * z01 + c2 * z03
            t11 = c1 * z11 + c2 * z13
            t12 = c1 * z12 + c2 * z23
            t13 = c1 * z13 + c2 * z33
            row = 2 * (f + a)
            for b in range(a, 4):
                col = 2 * (f + b)
                e1 = d1[j, b]
                e2 = d2[j, b]
                v00 = e1 * t00 + e2 * t02
                v01 = e1 * t01 + e2 * t03
                v10 = e1 * t10 + e2 * t12
                v11 = e1 * t11 + e2 * t13
                hess[row, col] += v00
                hess[row, col + 1] += v01
                hess[row + 1, col] += v10
                hess[row + 1, col + 1] += v11
                if b != a:
                    hess[col, row] += v00
                    hess[col + 1, row] += v01
                    hess[col, row + 1] += v10
                    hess[col + 1, row + 1] += v11
    parts[0] = u_stretch
    parts[1] = u_bend
    parts[2] = max_strain
    return u_stretch + u_bend


def mass_matrix(knots: np.ndarray, linear_density: float) -> np.ndarray:
    """Consistent mass matrix ``M_ij = mu int N_i N_j du`` (eq. 2.18–2.19), expanded to the
    ``(2n, 2n)`` layout of the flattened control points ``[x0, y0, x1, y1, ...]``.

    Gauss–Legendre with 4 points per span integrates the degree-6 products exactly.
    """
    quad = Quadrature.build(knots, 4)
    n_control = len(knots) - DEGREE - 1
    scalar = np.zeros((n_control, n_control))
    for j in range(quad.nodes.size):
        idx = quad.first[j] + np.arange(DEGREE + 1)
        scalar[np.ix_(idx, idx)] += quad.weights[j] * np.outer(quad.d0[j], quad.d0[j])
    return np.kron(linear_density * scalar, np.eye(2))


def add_point_masses(mass: np.ndarray, hose_mass: np.ndarray, basis: np.ndarray,
                     masses: np.ndarray) -> None:
    """Write ``hose_mass + sum_k m_k N(u_k) N(u_k)^T`` into ``mass`` (both ``(2n, 2n)``).

    A point mass ``m_k`` carried at rest arc length ``u_k`` moves with ``q(u_k) = N(u_k)^T p``,
    so its kinetic energy ``1/2 m_k |q'(u_k)|^2`` adds ``m_k N(u_k) N(u_k)^T`` to the scalar
    consistent mass matrix of eq. 2.18 (a Dirac term in the density ``mu``). ``basis[k]`` holds
    ``N(u_k)`` (rows of :func:`hosekit.bspline.basis_matrix`); the x and y blocks get the same
    scalar matrix and stay uncoupled.
    """
    scalar = hose_mass[0::2, 0::2] + linalg.matmul(basis.T * masses, basis)
    mass[0::2, 0::2] = scalar
    mass[1::2, 1::2] = scalar
