"""The state at the cohesive tip of a body in contact, for the contact-growth analysis.

The criticality of the leading cohesive point (:func:`body_criticality`), the
loaded length behind the tip (:func:`loaded_length`), the distance to the
nearest active contact point (:func:`contact_distance`) and the
:class:`~crackkit.fracture.tip.TipState` at the tip (:func:`body_tip_state`:
FE stress, and ``K`` from the Williams fit), used by
:func:`crackkit.analyses.contact_growth.grow_contact`.
"""
from __future__ import annotations

import math
from typing import Any

import numpy as np
import skfem

from ..errors import ParameterError
from ..contact.solver import ContactModel
from ..cohesive.insertion import leading_criticality
from ..fem.fields import nodal_stress
from ..fracture.tip import TipState
from ..fracture.tipstate import TipK, fit_radii, tip_k, tip_state

__all__ = ["body_criticality", "body_tip_state", "loaded_length", "contact_distance"]


def _vector_basis(body: Any) -> Any:
    """An ``ElementVector`` basis on the body's mesh with the body's numbering (dof ``2 s + c``)."""
    elem = {"P1": skfem.ElementTriP1, "P2": skfem.ElementTriP2}[body.element]
    return skfem.Basis(body.skmesh, skfem.ElementVector(elem()))


def body_criticality(ci: Any, end: int, trial: bool = False) -> float:
    """Criticality (< 1 intact, 1 onset, 2 broken) of the leading point of a :class:`BodyCohesive`.

    :func:`crackkit.cohesive.insertion.leading_criticality` of the body's interface along its path.

    Parameters
    ----------
    ci : BodyCohesive
        A body's cohesive interface (with its path).
    end : int
        Path end (0 or -1).
    trial : bool
        Read the trial history of the last assembly instead of the committed one.
    """
    path = np.asarray(ci.path, float)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    return leading_criticality(ci.interface, ci.interface.quadrature_arclength(path.T), length, end,
                               ci.trial if trial else ci.interface.state)


def loaded_length(ci: Any, end: int) -> float:
    """Arc length of the loaded part of interface ``ci``'s faces behind its cohesive tip at path end ``end``.

    From the farthest cohesive point that is not fully broken (committed
    history) to the tip: the broken part and the traction-free part carry no
    traction. The whole cohesive length when nothing is broken.
    """
    path = np.asarray(ci.path, float)
    prof = ci.profile()
    s, broken = prof["s"], prof["broken"]
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    live = ~broken
    if not np.any(live):
        return 0.0
    if end == -1:
        return float(length - np.min(s[live]))
    return float(np.max(s[live]))


def contact_distance(model: ContactModel, body_index: int, pos: Any) -> float:
    """Distance from ``pos`` to the nearest active contact point (``p > 0``, last evaluation) on body ``body_index``.

    Points of every pair whose slave or master is the body (current
    positions of the slave points); ``inf`` without an active point.
    """
    x0 = np.asarray(pos, float)
    d = math.inf
    for pr in model.pairs:
        if body_index not in (pr.slave.owner, pr.master.owner):
            continue
        pts = pr.last
        if pts is None or len(pts.p) == 0:
            continue
        act = np.asarray(pts.p) > 0
        if np.any(act):
            d = min(d, float(np.min(np.linalg.norm(np.asarray(pts.x)[act] - x0, axis=1))))
    return d


def body_tip_state(body: Any, u_body: np.ndarray, path: Any, end: int, *, stress: np.ndarray | None = None,
                   sif_method: str = "none", radii: tuple[float, float] | None = None, ci: Any = None,
                   d_boundary: float = math.inf, d_contact: float = math.inf, h_tip: float | None = None,
                   info: dict | None = None) -> TipState:
    """The :class:`~crackkit.fracture.tip.TipState` at the cohesive tip ``path.tip(end)`` of a contact body.

    Built by :func:`crackkit.fracture.tipstate.tip_state`, always with an
    :class:`~crackkit.fem.fields.FESampler` of the FE stress (for criteria with
    ``source="fields"``). ``sif_method="none"``: ``K_I = K_II = 0`` (only field
    criteria can use the state). ``sif_method="fit"``: ``K_I``, ``K_II`` from
    :func:`crackkit.fracture.tipstate.tip_k` (the Williams fit) on the displacements in
    the annulus :func:`crackkit.fracture.tipstate.fit_radii` (``radii``, or from the
    :func:`loaded_length` of the interface ``ci``, the element size ``h_tip`` and
    the distances ``d_boundary``, ``d_contact``, each capped at 0.9); ``info`` (a
    dict) receives ``r_in``, ``r_out``, ``l_load``, ``T``, ``residual``,
    ``points`` of the fit. A failed fit raises.
    """
    if sif_method not in ("none", "fit"):
        raise ParameterError("sif_method", sif_method, "none or fit")
    mat = body.material.linearized()
    basis = None
    if stress is None:
        basis = _vector_basis(body)
        stress = nodal_stress(basis, u_body[:body.model.n_u], mat)
    pos, direction = path.tip(end)
    k = TipK()
    if sif_method == "fit":
        l_load = loaded_length(ci, end) if ci is not None else float("nan")
        if radii is None and (ci is None or h_tip is None):
            raise ParameterError("radii", None, "(r_in, r_out), or the interface ci and h_tip")
        r_in, r_out = fit_radii(l_load, h_tip or 0.0, (d_boundary, d_contact), cap=0.9, radii=radii)
        k = tip_k("fit", basis or _vector_basis(body), u_body[:body.model.n_u], mat, pos, direction, path.points,
                  end, radii=(r_in, r_out))
        if info is not None:
            f = k.fit
            info.update(r_in=r_in, r_out=r_out, l_load=l_load, T=f.T, residual=f.residual, points=f.points,
                        d_boundary=d_boundary, d_contact=d_contact)
    return tip_state(pos, direction, mat, K_I=k.K_I, K_II=k.K_II, mesh=body.skmesh, stress=stress)
