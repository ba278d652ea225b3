"""Growing a cohesive crack along a computed path: when, where to, and by how much.

The crack ends in a cohesive segment whose far end (the *cohesive tip*, the
end of the path) is a node shared by both faces, so its opening is always
zero. The **leading cohesive point** is the interface point nearest to that
end that can open (for the nodal Lobatto rule: the last node behind the
tip). When it reaches its critical condition -- damage onset, where the
traction reaches the strength -- the driving criterion reads the fields
around the cohesive tip and picks the direction of the next segment:

* :func:`criticality` measures how far a point is along its law: below 1 the
  point is on its undamaged branch (``kappa / delta_onset``, i.e. the
  traction over the strength), 1 at onset, 2 when broken;
* :func:`tip_state` builds a :class:`crackkit.fracture.tip.TipState` at the cohesive
  tip with an :class:`crackkit.fem.fields.FESampler` of the finite-element stress
  (for criteria created with ``source="fields"`` and ``r_c``) and ``K_I``,
  ``K_II`` from the interaction integral around it (for criteria that only
  know K: MERR, or any criterion with ``source="k"``). The domain of the
  integral (radius ``sif_radius``) should enclose the process zone, so that
  the cohesive tractions lie where its weight is flat and the result is the
  far-field K;
* :func:`make_criteria` creates the criteria from the registry with the same
  parameters for all (unknown ones are dropped per criterion), with the
  given default ``source`` and ``r_c``. The cohesive analysis defaults to
  ``source="k"``: on the inclined-crack benchmark the field forms at
  ``r_c`` (a few cohesive elements) read the T-stress as well as K and the
  minimum of the sampled strain energy density is shallow (MSED in field
  form gave -19.6 and -34.4 deg at the two symmetric tips, MTS -39.1 and
  -36.6 deg, against -40.3 and -43.0 deg of LEFM), while K from the
  interaction integral gives the LEFM kinks within 0.5 deg.

``tip_state(..., sif_method="fit")`` reads K_I, K_II instead from a
least-squares fit of Williams' expansion (with Laurent terms) to the
displacements in an annulus beyond the cohesive zone (:func:`fit_radii`,
:func:`crackkit.fracture.tipfit.fit_williams`), which needs no traction-free faces
inside it: on ``cohesive-inclined`` (beta 30 and 45 deg) its MTS, MSED and
MERR kinks agree with LEFM within 0.02 deg at both tips.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np

from ..fracture.tip import TipState
from .base import UncoupledLaw

__all__ = ["criticality", "leading_point", "leading_criticality", "tip_state", "make_criteria",
           "tip_info", "cohesive_length", "fit_radii"]


def _mode_measure(kappa: np.ndarray, env: Any) -> np.ndarray:
    de, dc = float(env.delta_e), float(env.delta_c)
    if de <= 0.0:  # damage from the first opening (exponential): use the peak as onset
        de = float(getattr(env, "d", dc * 0.05))
    below = kappa / de
    above = 1.0 + (kappa - de) / max(dc - de, 1e-300)
    return np.where(kappa <= de, below, np.minimum(above, 2.0))


def criticality(law: Any, state: dict, delta_n: Any = None, delta_t: Any = None) -> np.ndarray:
    """How far points are along their law: < 1 undamaged, 1 at damage onset, 2 broken.

    For laws made of pure-mode envelopes (:class:`UncoupledLaw`), the largest
    of the two modes of ``kappa / delta_onset`` below the onset and
    ``1 + (kappa - delta_onset) / (delta_c - delta_onset)`` above it. For
    other laws, ``1 + damage`` once damaged, else the quadratic traction
    ratio ``sqrt((<t_n> / sigma_max)^2 + (t_t / tau_max)^2)`` at the given
    openings.
    """
    if isinstance(law, UncoupledLaw):
        kn = np.asarray(state["kappa_n"], float)
        kt = np.asarray(state["kappa_t"], float)
        return np.maximum(_mode_measure(kn, law.normal), _mode_measure(kt, law.shear))
    d = np.asarray(law.damage(state), float)
    if delta_n is None:
        return np.where(d > 0.0, 1.0 + d, 0.0)
    t_n, t_t = law.traction(delta_n, delta_t, state)
    ratio = np.hypot(np.maximum(t_n, 0.0) / law.sigma_max, np.asarray(t_t) / law.tau_max)
    return np.where(d > 0.0, 1.0 + d, np.minimum(ratio, 1.0))


def leading_point(model: Any, index: int, end: int) -> int | None:
    """Flat index of the leading cohesive point of crack ``index`` at path end ``end``.

    The interface point nearest to the end of the path, excluding points at
    the tip node itself (which cannot open). ``None`` without an interface.
    """
    ci = model.interfaces[index]
    if ci is None:
        return None
    s = model.arclength[index].ravel()
    length = model.cmesh.cracks[index].length
    tol = 1e-9 * max(length, 1.0)
    seg = float(np.min(ci.segment_lengths()))
    if end == -1:
        ok = s < length - max(tol, 1e-6 * seg)
        if not np.any(ok):
            return None
        cand = np.flatnonzero(ok)
        return int(cand[np.argmax(s[cand])])
    ok = s > max(tol, 1e-6 * seg)
    if not np.any(ok):
        return None
    cand = np.flatnonzero(ok)
    return int(cand[np.argmin(s[cand])])


def leading_criticality(model: Any, index: int, end: int, state: Any, u: np.ndarray | None = None) -> float:
    """:func:`criticality` of the leading point of crack ``index`` at ``end`` in history ``state``."""
    k = leading_point(model, index, end)
    if k is None:
        return 0.0
    ci = model.interfaces[index]
    st = {key: np.asarray(v).ravel()[k] for key, v in state[index].items()}
    if isinstance(ci.law, UncoupledLaw) or u is None:
        return float(criticality(ci.law, st))
    dn, dt = ci.opening(u)
    return float(criticality(ci.law, st, dn.ravel()[k], dt.ravel()[k]))


def tip_info(cmesh: Any, index: int, end: int) -> Any:
    """The :class:`crackkit.mesh.TipInfo` of crack ``index``'s end ``end``."""
    for t in cmesh.tips:
        if t.crack == index and t.end == end:
            return t
    return None


def cohesive_length(model: Any, index: int, end: int) -> float:
    """Arc length of the loaded (cohesive) part of crack ``index``'s faces behind end ``end``.

    From the end of the traction-free part to the tip; the whole path when
    the crack has no traction-free part.
    """
    path = model.cmesh.cracks[index]
    iv = model.cracks[index].free_interval()
    if iv is None:
        return float(path.length)
    return float(path.length - iv[1]) if end == -1 else float(iv[0])


def fit_radii(model: Any, index: int, end: int, radii: tuple[float, float] | None = None) -> tuple[float, float]:
    """Annulus ``(r_in, r_out)`` of the Williams fit at a cohesive tip.

    Default: ``r_in = max(2 l_c, 3 h_tip)`` with ``l_c`` the
    :func:`cohesive_length` (the faces' loaded part) and ``r_out = 4 r_in``,
    capped at half the :func:`crackkit.fracture.sif.clearance` (the distance to the
    boundary, holes, other tips and other cracks; then ``r_in <= r_out / 2``). Measured on ``cohesive-inclined`` (first kink,
    ``l_c = a_cz = 0.002``, orders -3..7): ``(2, 8) l_c`` gives the LEFM kinks
    within 0.03 deg, ``(1, 4) l_c`` within 0.5 deg, ``(0.5, 2) l_c`` (inside
    the process zone) only within 4.8 deg; wider annuli, up to
    ``(4, 16) l_c``, agree to 0.03 deg.
    """
    if radii is not None:
        r_in, r_out = (float(r) for r in radii)
        return r_in, r_out
    cmesh = model.cmesh
    r_in = max(2.0 * cohesive_length(model, index, end), 3.0 * float(cmesh.h_tip))
    r_out = 4.0 * r_in
    from ..fracture.sif import clearance

    d = clearance(cmesh, index, end).distance  # the SIF domains' rule: boundary, holes, other tips and cracks
    r_out = min(r_out, 0.5 * d)
    return min(r_in, 0.5 * r_out), r_out


def tip_state(model: Any, u: np.ndarray, index: int, end: int, *, stress: np.ndarray | None = None,
              sif_radius: float | None = None, with_k: bool = True, sif_method: str = "interaction",
              radii: tuple[float, float] | None = None) -> TipState:
    """The tip state at the cohesive tip (end ``end`` of crack ``index``'s path).

    Parameters
    ----------
    model : CohesiveModel
    u : ndarray
        Displacement.
    index, end : int
        The crack and its path end.
    stress : ndarray, optional
        Vertex stresses for the field sampler (computed if omitted).
    sif_radius : float, optional
        Radius of the interaction integral (``sif_method="interaction"``).
    with_k : bool
        Compute K_I, K_II (else 0).
    sif_method : {"interaction", "fit"}
        How K_I, K_II are read: the domain interaction integral (default), or
        the least-squares fit of Williams' expansion to the displacements in
        an annulus beyond the cohesive zone (:func:`crackkit.fracture.tipfit.fit_williams`,
        annulus :func:`fit_radii`), which needs no traction-free face inside
        the annulus' hole. A failed computation gives K = 0 (the record only).
    radii : (float, float), optional
        ``(r_in, r_out)`` of the fit (default :func:`fit_radii`).
    """
    from ..errors import ParameterError
    from ..fem.fields import FESampler
    from ..fracture.sif import compute_sif
    from ..fracture.tipfit import fit_williams

    if sif_method not in ("interaction", "fit"):
        raise ParameterError("sif_method", sif_method, "interaction or fit")

    path = model.cmesh.cracks[index]
    pos, direction = path.tip(end)
    if stress is None:
        stress = model.stress(u)
    sampler = FESampler(model.cmesh.mesh, stress, pos, direction)
    K_I = K_II = 0.0
    J = None
    if with_k:
        info = tip_info(model.cmesh, index, end)
        if sif_method == "fit":
            try:
                r_in, r_out = fit_radii(model, index, end, radii)
                f = fit_williams(model.basis, u, model.material, pos, direction, path.points,
                                 r_in=r_in, r_out=r_out, end=end)
                K_I, K_II = f.K_I, f.K_II
            except Exception:  # the record only: a failed fit must not stop the growth
                K_I = K_II = 0.0
        elif info is not None:
            try:
                k = compute_sif(model.basis, u, model.material, model.cmesh, info, "interaction", sif_radius)
                K_I, K_II, J = float(k.K_I), float(k.K_II), float(k.J)
            except Exception:  # the record only: a failed integral must not stop the growth
                K_I = K_II = 0.0
                J = None
    return TipState(K_I, K_II, model.material, J, (float(pos[0]), float(pos[1])), float(direction), sampler)


def make_criteria(names: Any, parameters: dict | None = None, *, r_c: float | None = None,
                  source: str = "k") -> dict:
    """Criteria by registered name, with shared parameters.

    Each criterion gets the entries of ``parameters`` its constructor accepts;
    those accepting ``source`` default to ``source`` and those accepting
    ``r_c`` to the given ``r_c`` (when not set in ``parameters``).
    """
    from ..registry import installed_components as components
    from ..registry import parameter_names

    comps = components()
    params = dict(parameters or {})
    out = {}
    for name in dict.fromkeys(names):
        cls = comps.criteria.get(name)
        accepted = parameter_names(cls)
        kw = {k: v for k, v in params.items() if accepted is None or k in accepted}
        if accepted is not None and "source" in accepted:
            kw.setdefault("source", source)
        if accepted is not None and "r_c" in accepted and r_c is not None:
            kw.setdefault("r_c", r_c)
        out[name] = comps.criteria.create(name, **kw)
    return out


def kink(criterion: Any, tip: TipState) -> float:
    """Kink angle (rad) of ``criterion`` at ``tip``; NaN if it cannot tell."""
    try:
        return float(criterion.kink_angle(tip))
    except Exception:
        return math.nan
