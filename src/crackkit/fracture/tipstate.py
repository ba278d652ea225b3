"""Building tip states: the one builder of LEFM, cohesive and contact tips, K at a tip, the fit's annulus.

Every growth analysis hands its criteria a :class:`~crackkit.fracture.tip.TipState`
built by :func:`tip_state` from a position, a direction, the (linearised)
material, K_I, K_II, J and, where the criteria may sample the computed
fields, the vertex stresses on the mesh (an :class:`~crackkit.fem.fields.FESampler`):

* LEFM growth (:func:`tip_states`): K_I, K_II, J of :func:`crackkit.fracture.sif.compute_sif`
  at every tip of a :class:`~crackkit.fracture.lefm.LinearSolution`, and the T-stress of the
  Williams fit in the SIF domain's annulus (:func:`fit_t_stress`; crackkit has no T-stress
  auxiliary field for the interaction integral);
* cohesive and contact growth (:func:`crackkit.cohesive.insertion.cohesive_tip_state`,
  :func:`crackkit.analyses.contact_growth.body_tip_state`): K from :func:`tip_k` at the
  cohesive tip, by the interaction integral or by the least-squares fit of Williams'
  expansion in the annulus :func:`fit_radii`, or none (field criteria only).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable

import numpy as np

from ..errors import ParameterError
from ..fem.fields import FESampler, nodal_stress
from .lefm import LinearSolution
from .sif import compute_sif, default_radius
from .tip import TipState
from .tipfit import WilliamsFit, fit_williams

__all__ = ["tip_state", "tip_states", "fit_t_stress", "fit_trusted", "straight_length", "T_FIT_INNER", "T_FIT_STRAIGHT", "TipK",
           "tip_k", "fit_radii", "tip_info", "K_METHODS"]

#: How :func:`tip_k` reads K at a tip.
K_METHODS = ("none", "interaction", "fit")

#: Inner radius of the T-stress fit's annulus (:func:`fit_t_stress`), a fraction of the outer one: the
#: annulus of :func:`crackkit.fracture.sif.williams_fit`.
T_FIT_INNER = 0.25

#: Largest outer radius of the T-stress fit, a fraction of the straight part of the crack behind the tip
#: (:func:`straight_length`): a kink of the path is a singular point of the field, so the tip's series
#: converges only inside it (measured figures: ``docs/criteria.md``, gmts).
T_FIT_STRAIGHT = 0.5

#: Direction change (rad) below which two segments of a path count as one straight part.
STRAIGHT_TOL = 1e-3


def tip_state(position: Any, direction: float, material: Any, *, K_I: float = 0.0, K_II: float = 0.0,
              J: float | None = None, mesh: Any = None, stress: np.ndarray | None = None,
              T: float | None = None, fields: Any = None) -> TipState:
    """The tip state criteria read: K's and J as given, the FE stress when given.

    Parameters
    ----------
    position : array_like
        Tip coordinates.
    direction : float
        Forward direction of the crack at the tip (rad, global).
    material : LinearElastic
        The (linearised) material at the tip.
    K_I, K_II : float
        Stress intensity factors (0 where K is not read: field criteria only).
    J : float, optional
        J integral (default: ``TipState``'s ``(K_I^2 + K_II^2) / E'``).
    mesh : skfem.MeshTri1, optional
    stress : ndarray, (3, n), optional
        Vertex stresses on ``mesh``: with both, the state samples the computed
        fields (:class:`~crackkit.fem.fields.FESampler`), else Williams' fields of the K's.
    T : float, optional
        T-stress, where a Williams fit read it (``TipK.fit.T``, :func:`fit_t_stress`).
    fields : FieldSampler, optional
        A sampler given as it is (a finite-strain solution's
        :class:`~crackkit.fem.fields.FiniteStrainSampler`); it wins over ``mesh``, ``stress``.
    """
    sampler = fields
    if sampler is None and mesh is not None and stress is not None:
        sampler = FESampler(mesh, stress, position, direction)
    return TipState(float(K_I), float(K_II), material, None if J is None else float(J),
                    (float(position[0]), float(position[1])), float(direction), sampler,
                    None if T is None else float(T))


def straight_length(points: Any, end: int, tol: float = STRAIGHT_TOL) -> float:
    """Length of the straight part of the polyline ``points`` behind its end ``end`` (-1 or 0).

    Segments whose direction differs from the last one's by less than ``tol`` (rad) count as straight.
    """
    pts = np.asarray(points, float)
    if end == 0:
        pts = pts[::-1]
    seg = pts[1:] - pts[:-1]                                  # walking to the tip
    ang = np.arctan2(seg[:, 1], seg[:, 0])
    turn = np.abs(np.angle(np.exp(1j * (ang - ang[-1]))))
    bent = np.nonzero(turn > tol)[0]
    first = int(bent[-1]) + 1 if bent.size else 0
    return float(np.linalg.norm(seg[first:], axis=1).sum())


def fit_t_stress(sol: LinearSolution, tip: Any, radius: float | None = None) -> float | None:
    """T-stress at ``tip`` of a solved LEFM configuration, by the Williams fit.

    The least-squares fit of Williams' expansion (:func:`crackkit.fracture.tipfit.fit_williams`,
    orders -3..7) to the displacements in the annulus ``T_FIT_INNER r_out <= r <= r_out``, with
    ``r_out`` the SIF domain's radius (``radius``; default :func:`crackkit.fracture.sif.default_radius`)
    but at most :data:`T_FIT_STRAIGHT` times the straight part of the crack behind the tip
    (:func:`straight_length`: after a kink, the last segment). crackkit's interaction integral has no
    T-stress auxiliary field; this is the fit the cohesive and contact tips use. A dense least squares
    per tip, so callers fit only for criteria that read T
    (:func:`crackkit.fracture.criteria.reads_t_stress`); accuracy and cost: ``docs/criteria.md``.

    Parameters
    ----------
    sol : LinearSolution
    tip : crackkit.mesh.TipInfo
        One of ``sol.cmesh.tips``.
    radius : float, optional
        Outer radius of the annulus before the cap.

    Returns
    -------
    float or None
        ``None`` where the fit cannot be made (too few nodes in the annulus, a singular system):
        a criterion then reads T as it would without it (``gmts``: 0).
    """
    points = np.asarray(sol.cmesh.cracks[tip.crack].points, float)
    r_d = default_radius(sol.cmesh, tip) if radius is None else float(radius)
    r_out = min(r_d, T_FIT_STRAIGHT * straight_length(points, tip.end))
    try:
        f = fit_williams(sol.basis, sol.u, sol.material, tip.position, tip.direction, points,
                         r_in=T_FIT_INNER * r_out, r_out=r_out, end=tip.end)
    except (ParameterError, np.linalg.LinAlgError):
        return None
    return float(f.T) if math.isfinite(f.T) else None


def tip_states(sol: LinearSolution, with_fields: bool = True, with_t_stress: bool = False) -> list[TipState]:
    """Tip states of every tip of a solved LEFM configuration (K_I, K_II, J of its SIFs, and T).

    ``with_fields``: sample the FE stress (field criteria), else Williams' fields of the K's.
    ``with_t_stress``: fill ``T`` (:func:`fit_t_stress` in the annulus of each tip's SIF domain
    radius; ``None`` where the fit cannot be made), read by ``gmts``; else ``T = None``.
    """
    stress = nodal_stress(sol.basis, sol.u, sol.material, sol.pressure) if with_fields else None
    mesh = sol.cmesh.mesh if with_fields else None
    return [tip_state(tip.position, tip.direction, sol.material, K_I=k.K_I, K_II=k.K_II, J=k.J, mesh=mesh,
                      stress=stress, T=fit_t_stress(sol, tip, k.radius) if with_t_stress else None)
            for tip, k in zip(sol.cmesh.tips, sol.sifs)]


@dataclass(frozen=True)
class TipK:
    """K at a tip as :func:`tip_k` read it.

    Attributes
    ----------
    K_I, K_II : float
    J : float or None
        From the interaction integral; ``None`` otherwise.
    fit : WilliamsFit or None
        The Williams fit (``method="fit"``): its annulus, T, misfit and points.
    """

    K_I: float = 0.0
    K_II: float = 0.0
    J: float | None = None
    fit: WilliamsFit | None = None


def tip_k(method: str, basis: Any, u: np.ndarray, material: Any, position: Any, direction: float,
          path_points: Any, end: int, *, radii: tuple[float, float] | None = None, cmesh: Any = None,
          tip: Any = None, sif_radius: float | None = None) -> TipK:
    """K_I, K_II (and J) at a tip of a finite-element solution.

    Parameters
    ----------
    method : {"none", "interaction", "fit"}
        ``"none"``: K = 0. ``"interaction"``: the domain interaction integral of
        radius ``sif_radius`` (:func:`crackkit.fracture.sif.compute_sif`; needs ``cmesh`` and
        its :class:`~crackkit.mesh.TipInfo` ``tip``). ``"fit"``: the least-squares fit of
        Williams' expansion (with Laurent terms) to the displacements in the annulus
        ``radii`` (:func:`crackkit.fracture.tipfit.fit_williams`), which needs traction-free
        faces only in the annulus.
    basis, u, material
        Vector displacement basis, displacement, linearised material.
    position, direction, path_points, end
        The tip, its forward direction, the crack's polyline and which end of it the tip is.
    radii : (float, float), optional
        ``(r_in, r_out)`` of the fit (required with ``"fit"``; :func:`fit_radii`).
    cmesh, tip, sif_radius
        The interaction integral's mesh, tip and radius.

    Raises
    ------
    ParameterError
        For an unknown method or missing inputs; the methods' own errors propagate
        (a caller that only records K catches them).
    """
    if method == "none":
        return TipK()
    if method == "interaction":
        if cmesh is None or tip is None:
            raise ParameterError("tip", tip, "the crack mesh and its tip for the interaction integral")
        k = compute_sif(basis, u, material, cmesh, tip, "interaction", sif_radius)
        return TipK(float(k.K_I), float(k.K_II), float(k.J))
    if method == "fit":
        if radii is None:
            raise ParameterError("radii", None, "(r_in, r_out) of the Williams fit")
        r_in, r_out = radii
        f = fit_williams(basis, u, material, position, direction, np.asarray(path_points, float),
                         r_in=r_in, r_out=r_out, end=end)
        return TipK(float(f.K_I), float(f.K_II), None, f)
    raise ParameterError("sif_method", method, "one of " + ", ".join(K_METHODS))


def fit_radii(l_load: float, h_tip: float, distances: Iterable[float] = (), *, cap: float = 0.5,
              radii: tuple[float, float] | None = None) -> tuple[float, float]:
    """Annulus ``(r_in, r_out)`` of the Williams fit at a cohesive tip.

    ``r_in = max(2 l_load, 3 h_tip)`` (beyond the loaded faces behind the tip,
    the process zone), ``r_out = 4 r_in``, capped at ``cap`` times each of the
    ``distances`` (the radius of convergence of the series: what is not the
    crack's own traction-free faces), then ``r_in <= r_out / 2``. Given
    ``radii`` are returned as they are.

    Two callers, two caps, kept as they were measured:

    * cohesive growth: ``l_load`` the loaded (cohesive) length, the one distance
      the :func:`crackkit.fracture.sif.clearance` of the tip (boundary, holes, other
      tips and cracks), ``cap = 0.5``. On ``cohesive-inclined`` (first kink,
      ``l_c = a_cz = 0.002``, orders -3..7): ``(2, 8) l_c`` gives the LEFM kinks
      within 0.03 deg, ``(1, 4) l_c`` within 0.5 deg, ``(0.5, 2) l_c`` (inside
      the process zone) only within 4.8 deg; wider annuli, up to ``(4, 16) l_c``,
      agree to 0.03 deg.
    * contact growth: ``l_load`` the not fully broken cohesive length, the
      distances to the nearest boundary (on the wedge the slot bottom at the
      mouth) and to the nearest active contact point of the body (faces loaded by
      the tool are not traction-free), ``cap = 0.9``: on the wedge the mouth at
      0.40 sets ``r_out = 0.36``; half of it would change the recorded kinks
      (``tests/test_contact_growth.py``), so the cap is a parameter, not one number.

    Parameters
    ----------
    l_load : float
        Loaded length of the faces behind the tip.
    h_tip : float
        Element size at the tip.
    distances : iterable of float
        Distances that cap ``r_out`` (``inf`` for none).
    cap : float
        Fraction of each distance ``r_out`` may reach.
    radii : (float, float), optional
        A fixed annulus.
    """
    if radii is not None:
        r_in, r_out = (float(r) for r in radii)
        return r_in, r_out
    r_in = max(2.0 * float(l_load), 3.0 * float(h_tip))
    r_out = min([4.0 * r_in, *(cap * float(d) for d in distances)])
    return min(r_in, 0.5 * r_out), r_out


def fit_trusted(r_in: float, l_load: float, h_tip: float) -> tuple[bool, str]:
    """Whether a Williams fit on the annulus from ``r_in`` can be vouched for, and why not.

    The annulus must start beyond the loaded length of the faces behind the cohesive tip (the
    process zone: on ``cohesive-inclined`` an annulus ``(1, 4) l_c`` gave the LEFM kinks within
    0.5 deg, ``(0.5, 2) l_c`` only within 4.8 deg, see :func:`fit_radii`) and two elements from the
    tip. The caps of :func:`fit_radii` (a boundary, a contact point near the tip) can pull it inside.

    Returns
    -------
    (bool, str)
        ``(True, "")``, or ``(False, reason)``.
    """
    why = []
    if math.isfinite(l_load) and r_in < l_load * (1.0 - 1e-9):
        why.append(f"annulus starts at r_in = {r_in:.3g}, inside the loaded length {l_load:.3g}")
    if r_in < 2.0 * h_tip * (1.0 - 1e-9):
        why.append(f"annulus starts at r_in = {r_in:.3g}, within two elements ({h_tip:.3g}) of the tip")
    return (not why), "; ".join(why)


def tip_info(cmesh: Any, index: int, end: int) -> Any:
    """The :class:`crackkit.mesh.TipInfo` of crack ``index``'s end ``end`` (``None`` if it is not a tip)."""
    for t in cmesh.tips:
        if t.crack == index and t.end == end:
            return t
    return None
