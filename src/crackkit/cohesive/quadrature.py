"""Quadrature rules and line shape functions of the cohesive segments.

``"lobatto"`` (default; Gauss-Lobatto, nodal integration for ``n_points =
nne``: the trapezoidal rule for P1 and Simpson's rule for P2) and
``"newton-cotes"`` (closed Newton-Cotes, equally spaced points; the same rules
as Lobatto for 2 and 3 points) put the integration points on the nodes, which
decouples the nodal pairs and avoids the spurious traction oscillations that
Gauss integration produces with a stiff initial cohesive stiffness
(Schellekens & de Borst 1993). ``"gauss"`` (Gauss-Legendre) is available.
"""
from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..validate import choice, integer

__all__ = ["QUADRATURES", "quadrature_rule", "line_shape"]

#: The quadrature rules of :func:`quadrature_rule`.
QUADRATURES = ("lobatto", "newton-cotes", "gauss")


def quadrature_rule(kind: str = "lobatto", n: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """Points and weights on [-1, 1].

    Parameters
    ----------
    kind : {"lobatto", "newton-cotes", "gauss"}
        Gauss-Lobatto (end points included), closed Newton-Cotes, or
        Gauss-Legendre.
    n : int
        Number of points (>= 2 for Lobatto and Newton-Cotes, which has at most
        7 points to keep positive weights; >= 1 for Gauss).

    Returns
    -------
    xi, w : ndarray
        Points (increasing) and weights, ``sum(w) == 2``.
    """
    kind = choice("quadrature", kind, QUADRATURES)
    if kind == "gauss":
        n = integer("n_points", n, ge=1)
        xi, w = np.polynomial.legendre.leggauss(n)
        return xi, w
    n = integer("n_points", n, ge=2)
    if kind == "newton-cotes":
        if n > 7:
            raise ParameterError("n_points", n, "2 to 7 for Newton-Cotes (higher orders have negative weights)")
        xi = np.linspace(-1.0, 1.0, n)
        k = np.arange(n)
        V = xi[None, :] ** k[:, None]
        moments = np.where(k % 2 == 0, 2.0 / (k + 1.0), 0.0)
        w = np.linalg.solve(V, moments)
        return xi, w
    # Gauss-Lobatto: end points and the roots of P'_{n-1}
    P = np.polynomial.legendre.Legendre.basis(n - 1)
    inner = np.sort(P.deriv().roots().real) if n > 2 else np.zeros(0)
    xi = np.concatenate([[-1.0], inner, [1.0]])
    w = 2.0 / (n * (n - 1) * P(xi) ** 2)
    return xi, w


def line_shape(order: int, xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shape functions and derivatives of a 2-node (order 1) or 3-node (order 2) line.

    Nodes at ``xi = -1, 1`` (and 0 for the mid-node). Returns ``N, dN`` of
    shape ``(nne,) + xi.shape``.
    """
    xi = np.asarray(xi, dtype=float)
    if order == 1:
        N = np.stack([(1.0 - xi) / 2.0, (1.0 + xi) / 2.0])
        dN = np.stack([np.full_like(xi, -0.5), np.full_like(xi, 0.5)])
    elif order == 2:
        N = np.stack([xi * (xi - 1.0) / 2.0, xi * (xi + 1.0) / 2.0, 1.0 - xi * xi])
        dN = np.stack([xi - 0.5, xi + 0.5, -2.0 * xi])
    else:
        raise ParameterError("order", order, "1 or 2")
    return N, dN
