"""K_I, K_II and T from a least-squares fit of Williams' expansion to the FE displacements.

The displacement near a tip of a crack with straight traction-free faces is
Williams' series (Williams 1957; in the form of Karihaloo & Xiao 2001)

``u = sum_n r^(n/2) / (2 mu) [a_n f_n^I(theta) + b_n f_n^II(theta)]``

with, for ``h = n/2`` and ``s = (-1)^n``,

* ``f^I_x = (kappa + h + s) cos(h t) - h cos((h - 2) t)``,
  ``f^I_y = (kappa - h - s) sin(h t) + h sin((h - 2) t)``;
* ``f^II_x = (kappa + h - s) sin(h t) - h sin((h - 2) t)``,
  ``f^II_y = -(kappa - h + s) cos(h t) - h cos((h - 2) t)``.

Then ``K_I = sqrt(2 pi) a_1``, ``K_II = sqrt(2 pi) b_1`` (crackkit's sign:
the ``n = 1`` terms are :func:`crackkit.fracture.williams.displacement`), ``T = 4 a_2``;
``n = 0`` and the mode-II ``n = 2`` term are the rigid motions. Every term is
traction-free on ``theta = +-pi`` and in equilibrium (checked term by term in
``tests/test_tip_fit.py``).

:func:`fit_williams` fits the series to the displacement DOFs (P1 vertices,
P2 vertices and edge midpoints) in an annulus ``r_in <= r <= r_out`` around
the tip, by linear least squares. Inside an annulus the Laurent terms
``n < 0`` are admissible too (the annulus excludes the tip); they absorb what
lies inside ``r_in`` and does not follow the straight-crack series -- above
all a cohesive process zone, whose tractions act on the faces at
``r < r_in``: outside it the faces are traction-free and the field is
exactly a (Laurent-)Williams series about the cohesive tip. The fit needs no
traction-free face inside a domain around the tip (unlike the interaction
integral), only in the annulus, which can be placed beyond the process zone.

Choice of the defaults (measured, P2, ``tests/test_tip_fit.py`` and the
figures in ``docs/cohesive.md``): orders ``n = -3 .. 7`` (both modes, 22
unknowns) and, on a traction-free crack, ``r_in = 0.25 r_out`` with the
interaction integral's default radius as ``r_out``. At a cohesive tip
:func:`crackkit.cohesive.insertion.cohesive_tip_state` with ``sif_method="fit"``
puts ``r_in`` at 2 cohesive lengths (the loaded part of the faces behind the
tip) and ``r_out`` at 4 ``r_in``.

Limitations: the faces in the annulus must be straight (a kinked path behind
the tip bends the faces away from ``theta = +-pi``; points behind the tip get
the branch of their side of the path, as in the interaction integral, but
the series is still the straight-crack one), and ``r_out`` must stay below
the distance to the nearest boundary or other tip (the radius of
convergence of the series).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import skfem

from ..errors import ParameterError
from ..geometry import sides_of_path

__all__ = ["WilliamsFit", "series_displacement", "fit_williams", "side_branch", "DEFAULT_ORDERS"]

DEFAULT_ORDERS: tuple[int, ...] = tuple(range(-3, 8))


def series_displacement(n: int, r: np.ndarray, theta: np.ndarray, mu: float,
                        kappa: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Displacements of the order-``n`` Williams terms of unit coefficient.

    Parameters
    ----------
    n : int
        Order (``r^(n/2)`` in the displacement).
    r, theta : ndarray
        Polar coordinates in the tip frame.
    mu, kappa : float
        Shear modulus and Kolosov constant.

    Returns
    -------
    uxI, uyI, uxII, uyII : ndarray
        Mode-I and mode-II term (``a_n = 1``, ``b_n = 1``).
    """
    h = 0.5 * n
    s = -1.0 if n % 2 else 1.0
    g = np.asarray(r, float) ** h / (2.0 * mu)
    t = np.asarray(theta, float)
    ch, sh = np.cos(h * t), np.sin(h * t)
    c2, s2 = np.cos((h - 2) * t), np.sin((h - 2) * t)
    uxI = g * ((kappa + h + s) * ch - h * c2)
    uyI = g * ((kappa - h - s) * sh + h * s2)
    uxII = g * ((kappa + h - s) * sh - h * s2)
    uyII = -g * ((kappa - h + s) * ch + h * c2)
    return uxI, uyI, uxII, uyII


@dataclass(frozen=True)
class WilliamsFit:
    """Result of :func:`fit_williams`.

    Attributes
    ----------
    K_I, K_II, T : float
        Stress intensity factors and T-stress (tip frame).
    orders : tuple of int
        Orders ``n`` of the fitted terms.
    a, b : ndarray
        Mode-I and mode-II coefficients, one per order.
    r_in, r_out : float
        The annulus.
    points : int
        Number of displacement points fitted (two equations each).
    residual : float
        RMS misfit over RMS displacement (rigid motion included).
    """

    K_I: float
    K_II: float
    T: float
    orders: tuple
    a: np.ndarray
    b: np.ndarray
    r_in: float
    r_out: float
    points: int
    residual: float


def _dof_points(basis: skfem.Basis) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """x and y DOFs of the displacement points, their locations and one adjacent element each."""
    mesh = basis.mesh
    nd = basis.nodal_dofs
    owner_v = np.empty(mesh.p.shape[1], dtype=np.int64)
    owner_v[mesh.t.ravel()] = np.tile(np.arange(mesh.t.shape[1]), 3)
    xs, ys, loc, own = [nd[0]], [nd[1]], [mesh.p], [owner_v]
    fd = basis.facet_dofs
    if fd.size:
        xs.append(fd[0])
        ys.append(fd[1])
        loc.append(0.5 * (mesh.p[:, mesh.facets[0]] + mesh.p[:, mesh.facets[1]]))
        own.append(mesh.f2t[0])
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(loc, axis=1), np.concatenate(own)


def side_branch(theta: np.ndarray, points_behind: Callable[[np.ndarray], np.ndarray], path_points: Any,
                end: int) -> np.ndarray:
    """Tip-frame angles kept continuous across a (curved) crack behind the tip.

    Points behind the tip (``|theta| > pi / 2``) get the branch of the side of
    the path they lie on: ``theta`` in ``(0, 2 pi)`` on the left of the path
    (as seen walking to the tip), in ``(-2 pi, 0)`` on its right, so that
    ``theta = +-pi`` are the two faces even where the faces are not straight.
    The rule of the interaction integral
    (:func:`crackkit.fracture.sif.interaction_integral`) and of the Williams fit.

    Parameters
    ----------
    theta : ndarray
        Angles from ``arctan2`` in the tip frame (any shape; changed in place and returned).
    points_behind : callable
        ``points_behind(mask)``: the ``(k, 2)`` global points that tell the side of the
        ``k`` angles selected by the boolean ``mask`` (of ``theta``'s shape), in the
        order of ``theta[mask]``.
    path_points : array_like, (m, 2)
        The crack's polyline.
    end : {-1, 0}
        Which end of the polyline the tip is.
    """
    behind = np.abs(theta) > 0.5 * np.pi
    if np.any(behind):
        side = sides_of_path(np.asarray(path_points, float), points_behind(behind))
        if end == 0:
            side = -side
        tb = theta[behind]
        tb = np.where((side > 0) & (tb < 0), tb + 2 * np.pi, tb)
        tb = np.where((side < 0) & (tb > 0), tb - 2 * np.pi, tb)
        theta[behind] = tb
    return theta


def fit_williams(basis: skfem.Basis, u: np.ndarray, material, position, direction: float,
                 path_points: np.ndarray, *, r_in: float, r_out: float, end: int = -1,
                 orders: tuple[int, ...] = DEFAULT_ORDERS) -> WilliamsFit:
    """Least-squares fit of Williams' expansion to the FE displacements in an annulus.

    Parameters
    ----------
    basis : skfem.Basis
        Vector displacement basis (P1 or P2) of ``u``.
    u : ndarray
        Displacement DOF vector.
    material : LinearElastic
        Linearised material (``mu``, ``kappa``).
    position : array_like
        Tip coordinates.
    direction : float
        Forward direction of the crack at the tip (rad, global).
    path_points : ndarray, (m, 2)
        The crack's polyline (to tell the sides of points behind the tip).
    r_in, r_out : float
        The annulus ``r_in <= r <= r_out`` of fitted points.
    end : {-1, 0}
        Which end of ``path_points`` the tip is.
    orders : tuple of int
        Orders ``n`` of the terms (both modes each). Must contain 0, 1 and 2.

    Returns
    -------
    WilliamsFit
    """

    orders = tuple(int(n) for n in orders)
    if not {0, 1, 2} <= set(orders):
        raise ParameterError("orders", orders, "orders including 0, 1 and 2 (rigid motion, K, T)")
    if not 0.0 <= r_in < r_out:
        raise ParameterError("r_in", r_in, f"0 <= r_in < r_out = {r_out:g}")
    mesh = basis.mesh
    x0 = np.asarray(position, float)
    c, s = math.cos(direction), math.sin(direction)
    R = np.array([[c, s], [-s, c]])  # global -> tip frame
    dx_, dy_, loc, own = _dof_points(basis)
    rel = loc - x0[:, None]
    rr = np.hypot(rel[0], rel[1])
    keep = (rr >= r_in) & (rr <= r_out) & (rr > 1e-12 * r_out)
    dx_, dy_, loc, own, rr = dx_[keep], dy_[keep], loc[:, keep], own[keep], rr[keep]
    xl = R @ (loc - x0[:, None])
    # branch of theta from the side of the path of the point's element
    th = side_branch(np.arctan2(xl[1], xl[0]), lambda behind: mesh.p[:, mesh.t[:, own[behind]]].mean(axis=1).T,
                     path_points, end)
    npts = rr.size
    if 2 * npts < 4 * len(orders):
        raise ParameterError("r_out", r_out, f"an annulus holding enough nodes ({npts} for {2 * len(orders)} "
                             "unknowns)")
    uu = np.asarray(u, float)
    ul = R @ np.vstack([uu[dx_], uu[dy_]])  # tip-frame components
    rho = rr / r_out  # scaled radius: columns of order 1
    cols = []
    for n in orders:  # a handful of orders: the columns are vectorised over the points
        uxI, uyI, uxII, uyII = series_displacement(n, rho, th, material.mu, material.kappa)
        cols.append(np.concatenate([uxI, uyI]))
        cols.append(np.concatenate([uxII, uyII]))
    A = np.array(cols).T
    rhs = np.concatenate([ul[0], ul[1]])
    scale = np.linalg.norm(A, axis=0)
    coef, *_ = np.linalg.lstsq(A / scale, rhs, rcond=None)
    coef = coef / scale
    misfit = float(np.sqrt(np.mean((A @ coef - rhs) ** 2)) / max(np.sqrt(np.mean(rhs**2)), 1e-300))
    w = r_out ** (-0.5 * np.array(orders, float))  # back from the scaled radius
    a, b = coef[0::2] * w, coef[1::2] * w
    i1, i2 = orders.index(1), orders.index(2)
    root = math.sqrt(2.0 * math.pi)
    return WilliamsFit(float(root * a[i1]), float(root * b[i1]), float(4.0 * a[i2]), orders, a, b,
                       float(r_in), float(r_out), int(npts), misfit)
