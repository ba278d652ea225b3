"""Leading (singular) terms of Williams' near-tip fields, in the tip frame.

The tip frame has x along the crack's forward direction and y to its left;
``theta`` is measured counter-clockwise from x, in (-pi, pi]. Formulas as in
Anderson, *Fracture Mechanics*, 3rd ed., Tables 2.1 and 2.2.
"""
from __future__ import annotations

import numpy as np


def stress(K_I, K_II, r, theta):
    """Cartesian stresses (sxx, syy, sxy) of the singular field.

    Parameters
    ----------
    K_I, K_II : float or array
        Stress intensity factors.
    r, theta : array_like
        Polar coordinates about the tip (``r > 0``).
    """
    r = np.asarray(r, dtype=float)
    t = np.asarray(theta, dtype=float)
    f = 1.0 / np.sqrt(2.0 * np.pi * r)
    c, s = np.cos(t / 2), np.sin(t / 2)
    c3, s3 = np.cos(3 * t / 2), np.sin(3 * t / 2)
    sxx = f * (K_I * c * (1 - s * s3) - K_II * s * (2 + c * c3))
    syy = f * (K_I * c * (1 + s * s3) + K_II * s * c * c3)
    sxy = f * (K_I * s * c * c3 + K_II * c * (1 - s * s3))
    return sxx, syy, sxy


def displacement(K_I, K_II, r, theta, mu, kappa):
    """Displacements (ux, uy) of the singular field (rigid motion excluded)."""
    r = np.asarray(r, dtype=float)
    t = np.asarray(theta, dtype=float)
    g = np.sqrt(r / (2.0 * np.pi)) / (2.0 * mu)
    c, s = np.cos(t / 2), np.sin(t / 2)
    ux = g * (K_I * c * (kappa - 1 + 2 * s**2) + K_II * s * (kappa + 1 + 2 * c**2))
    uy = g * (K_I * s * (kappa + 1 - 2 * c**2) - K_II * c * (kappa - 1 - 2 * s**2))
    return ux, uy


def displacement_gradient(K_I, K_II, r, theta, mu, kappa):
    """Gradient of the singular displacement, (dux/dx, dux/dy, duy/dx, duy/dy).

    Computed analytically through the chain rule in polar coordinates.
    """
    r = np.asarray(r, dtype=float)
    t = np.asarray(theta, dtype=float)
    c, s = np.cos(t / 2), np.sin(t / 2)
    g = np.sqrt(r / (2.0 * np.pi)) / (2.0 * mu)
    # u = g(r) * a(theta); du/dr = u / (2 r); du/dtheta = g * a'(theta)
    ax = K_I * c * (kappa - 1 + 2 * s**2) + K_II * s * (kappa + 1 + 2 * c**2)
    ay = K_I * s * (kappa + 1 - 2 * c**2) - K_II * c * (kappa - 1 - 2 * s**2)
    # derivatives of the angular parts, d/dtheta (c = cos(t/2), s = sin(t/2))
    dc, ds = -s / 2, c / 2
    dax = (K_I * (dc * (kappa - 1 + 2 * s**2) + c * 4 * s * ds)
           + K_II * (ds * (kappa + 1 + 2 * c**2) + s * 4 * c * dc))
    day = (K_I * (ds * (kappa + 1 - 2 * c**2) - s * 4 * c * dc)
           - K_II * (dc * (kappa - 1 - 2 * s**2) - c * 4 * s * ds))
    dr_x, dr_y = np.cos(t), np.sin(t)
    dt_x, dt_y = -np.sin(t) / r, np.cos(t) / r
    dux_dr, duy_dr = g * ax / (2 * r), g * ay / (2 * r)
    dux_dt, duy_dt = g * dax, g * day
    return (dux_dr * dr_x + dux_dt * dt_x, dux_dr * dr_y + dux_dt * dt_y,
            duy_dr * dr_x + duy_dt * dt_x, duy_dr * dr_y + duy_dt * dt_y)
