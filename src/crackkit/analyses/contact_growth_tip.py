"""The state at the cohesive tip of a body in contact, for the contact-growth analysis.

The criticality of the leading cohesive point (:func:`body_criticality`), the
loaded length behind the tip (:func:`loaded_length`), the distance to the
nearest active contact point (:func:`contact_distance`) and the
:class:`~crackkit.fracture.tip.TipState` at the tip (:func:`body_tip_state`:
FE stress, and ``K`` from the Williams fit), used by
:func:`crackkit.analyses.contact_growth.grow_contact`.

Finite strain (a body with ``large_deformation=True``): the state samples the
solution with a :class:`~crackkit.fem.fields.FiniteStrainSampler` (the energy
density ``W(F)`` of the body's material and the Cauchy stress, on the
reference configuration), and the Williams fit, made with the linearised
material, is moved out to a ring where ``|Grad u| <= strain_limit``
(:func:`small_strain_ring`). :func:`read_tip` makes both readings ("energy":
the criteria on the sampled fields at ``r_c``; "williams": on the fit's K).
"""
from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import skfem

from ..errors import CrackkitError, ParameterError
from ..contact.solver import ContactModel
from ..cohesive.insertion import leading_criticality
from ..fem.fields import FiniteStrainSampler, nodal_gradient, nodal_stress
from ..fracture.criteria import kink
from ..fracture.tip import TipState
from ..cohesive.insertion import residual_k, zone_k_on
from ..fracture.sif import SIFResult, tip_element_size
from ..fracture.tipstate import TipK, fit_radii, fit_trusted, tip_info, tip_k, tip_state
from ..fracture.zone_k import ZoneK

__all__ = ["body_criticality", "body_tip_state", "loaded_length", "contact_distance", "body_fields",
           "small_strain_ring", "body_zone_k", "body_residual_k", "zone_trusted", "read_tip", "kinks_at_new_tips",
           "FitFailed"]

#: Growth factor of ``r_in`` per trial of :func:`small_strain_ring`.
RING_GROWTH = 1.25


class FitFailed(Exception):
    """The Williams fit at a cohesive tip failed (:func:`read_tip`); the message says why."""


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


def body_zone_k(ci: Any, u_body: np.ndarray, end: int) -> ZoneK:
    """:func:`~crackkit.cohesive.insertion.zone_k_on` interface ``ci`` of a contact body, along ``ci.path``."""
    return zone_k_on(ci.interface, u_body, ci.path, end)


def body_residual_k(body: Any, u_body: np.ndarray, ci: Any, end: int, *, d_contact: float = math.inf,
                    pressure: np.ndarray | None = None) -> SIFResult:
    """:func:`~crackkit.cohesive.insertion.residual_k` at the cohesive tip of a contact body.

    The tractions of interface ``ci`` on both faces, the domain kept inside 0.9
    of the distance ``d_contact`` to the nearest contact point (whose pressure
    it does not hold); the linearised material, the vertex ``pressure`` of a
    mixed body. The complement of :func:`body_zone_k`.
    """
    cmesh = body.mesh
    info = tip_info(cmesh, ci.spec.crack, end) if hasattr(cmesh, "tips") else None
    if info is None:
        raise ParameterError("end", end, f"an end of crack {ci.spec.crack} of body {body.name!r} that is a tip")
    u = np.asarray(u_body, float)
    return residual_k(_vector_basis(body), u[:body.model.n_u], body.material.linearized(), cmesh, info,
                      ci.interface.face_loads(u, info.direction), cap=0.9 * float(d_contact), pressure=pressure)


#: The zone reading's limits (:func:`zone_trusted`): segments in the zone, elements across the
#: residual's domain, the distance (over the crack's length) beyond which the semi-infinite weight
#: function is not trusted, and the share of K allowed from there.
ZONE_MIN_SEGMENTS, ZONE_MIN_ELEMENTS, ZONE_MAX_FRACTION, ZONE_FAR_SHARE = 3, 3.0, 0.25, 0.05


def zone_trusted(zone: ZoneK, residual: SIFResult, h_tip: float, crack_length: float) -> tuple[bool, str]:
    """Whether the zone reading can be vouched for, and if not why.

    It cannot when the zone holds fewer than :data:`ZONE_MIN_SEGMENTS` segments
    (its tractions unresolved), when the residual's domain spans fewer than
    :data:`ZONE_MIN_ELEMENTS` tip elements (squeezed by a contact point or the
    boundary), or when more than :data:`ZONE_FAR_SHARE` of K comes from tractions
    farther than :data:`ZONE_MAX_FRACTION` of the crack's length behind the tip
    (where the semi-infinite crack's weight function no longer holds).
    """
    if zone.segments < ZONE_MIN_SEGMENTS:
        return False, f"the zone holds {zone.segments} segments (< {ZONE_MIN_SEGMENTS})"
    if residual.radius < ZONE_MIN_ELEMENTS * h_tip:
        return False, (f"the residual's domain (radius {residual.radius:.3g}) spans fewer than "
                       f"{ZONE_MIN_ELEMENTS:g} tip elements ({h_tip:.3g})")
    far = zone.share_beyond(ZONE_MAX_FRACTION * crack_length)
    if far > ZONE_FAR_SHARE:
        return False, (f"{far:.1%} of K comes from tractions farther than {ZONE_MAX_FRACTION:g} of the crack "
                       f"({ZONE_MAX_FRACTION * crack_length:.3g}) behind the tip")
    return True, ""


def body_fields(body: Any, u_body: np.ndarray) -> dict:
    """The vertex fields :func:`body_tip_state` samples, computed once for every tip of a body.

    Small strain: ``{"stress": ...}``, the vertex stresses of the linearised
    material. Finite strain: ``{"grad": ...}``, the vertex displacement gradients
    (:func:`~crackkit.fem.fields.nodal_gradient`), and ``"pressure"`` (the vertex
    pressures) of a mixed u-p body.
    """
    u = np.asarray(u_body, float)
    model = body.model
    if not model.finite:
        return {"stress": nodal_stress(_vector_basis(body), u[:model.n_u], body.material.linearized())}
    out = {"grad": nodal_gradient(_vector_basis(body), u[:model.n_u])}
    if model.mixed:  # P1 pressure dofs -> vertex values
        out["pressure"] = u[model.n_u:model.n_u + model.n_p][model.basis_p.nodal_dofs[0]]
    return out


def _ring_gradient(mesh: Any, grad: np.ndarray, pos: np.ndarray, r_in: float, r_out: float) -> float:
    """Largest ``|Grad u|`` (Frobenius) at the vertices in the annulus ``r_in <= r <= r_out`` (0 if none)."""
    r = np.hypot(mesh.p[0] - pos[0], mesh.p[1] - pos[1])
    sel = (r >= r_in) & (r <= r_out)
    if not np.any(sel):
        return 0.0
    return float(np.max(np.sqrt(np.einsum("ijn,ijn->n", grad[:, :, sel], grad[:, :, sel]))))


def small_strain_ring(mesh: Any, grad: np.ndarray, pos: Any, r_in: float, r_out: float, r_max: float,
                      limit: float) -> tuple[float, float, float]:
    """The Williams fit's annulus moved out until ``|Grad u| <= limit`` on it.

    From ``(r_in, r_out)`` (:func:`~crackkit.fracture.tipstate.fit_radii`), ``r_in``
    grows by :data:`RING_GROWTH` per trial, ``r_out = min(4 r_in, r_max)`` and
    ``r_in <= r_out / 2``, until the largest ``|Grad u|`` (Frobenius norm of the
    vertex gradients) in the annulus is at most ``limit`` or the annulus cannot
    move further (``r_max``: the cap of the boundary and of the contact points).

    Returns
    -------
    (r_in, r_out, gradient)
        The annulus and the largest ``|Grad u|`` on it (above ``limit`` when the cap was reached first).
    """
    p = np.asarray(pos, float)
    g = _ring_gradient(mesh, grad, p, r_in, r_out)
    while g > limit:
        r_out_new = min(4.0 * RING_GROWTH * r_in, max(r_max, r_out))
        r_in_new = min(RING_GROWTH * r_in, 0.5 * r_out_new)
        if r_in_new <= r_in * (1.0 + 1e-9):
            break
        r_in, r_out = r_in_new, r_out_new
        g = _ring_gradient(mesh, grad, p, r_in, r_out)
    return r_in, r_out, g


def body_tip_state(body: Any, u_body: np.ndarray, path: Any, end: int, *, stress: np.ndarray | None = None,
                   sif_method: str = "none", radii: tuple[float, float] | None = None, ci: Any = None,
                   d_boundary: float = math.inf, d_contact: float = math.inf, h_tip: float | None = None,
                   info: dict | None = None, grad: np.ndarray | None = None, pressure: np.ndarray | None = None,
                   strain_limit: float = 0.05) -> TipState:
    """The :class:`~crackkit.fracture.tip.TipState` at the cohesive tip ``path.tip(end)`` of a contact body.

    Built by :func:`crackkit.fracture.tipstate.tip_state`, always with a sampler of
    the solution (for criteria with ``source="fields"``): small strain, an
    :class:`~crackkit.fem.fields.FESampler` of the FE stress; finite strain
    (``body.large_deformation``), a :class:`~crackkit.fem.fields.FiniteStrainSampler`
    (energy density ``W(F)`` of the body's material, Cauchy stress). ``sif_method="none"``:
    ``K_I = K_II = 0`` (only field criteria can use the state). ``sif_method="fit"``:
    ``K_I``, ``K_II`` and ``T`` from :func:`crackkit.fracture.tipstate.tip_k` (the
    Williams fit, linearised material) on the displacements in the annulus
    :func:`crackkit.fracture.tipstate.fit_radii` (``radii``, or from the
    :func:`loaded_length` of the interface ``ci``, the element size ``h_tip`` and
    the distances ``d_boundary``, ``d_contact``, each capped at 0.9); under finite
    strain and without fixed ``radii`` moved out to where ``|Grad u| <=
    strain_limit`` (:func:`small_strain_ring`). ``info`` (a dict) receives
    ``r_in``, ``r_out``, ``l_load``, ``T``, ``residual``, ``points`` of the fit,
    ``trusted`` and ``untrusted_why`` (:func:`crackkit.fracture.tipstate.fit_trusted`: the
    annulus pulled inside the process zone or to the tip by a cap; fixed ``radii`` are
    trusted), and ``grad_max``, the largest ``|Grad u|`` on the ring, under finite strain. A
    failed fit raises.

    ``stress`` (small strain) or ``grad`` and ``pressure`` (finite strain) are the
    vertex fields of :func:`body_fields`, computed here when not given.
    """
    if sif_method not in ("none", "fit"):
        raise ParameterError("sif_method", sif_method, "none or fit")
    mat = body.material.linearized()
    finite = bool(body.model.finite)
    basis = None
    if (stress is None and not finite) or (grad is None and finite):
        pre = body_fields(body, u_body)
        stress, grad, pressure = pre.get("stress"), pre.get("grad"), pre.get("pressure")
    pos, direction = path.tip(end)
    sampler = None
    if finite:
        sampler = FiniteStrainSampler(body.skmesh, grad, body.model.material, pos, direction, pressure=pressure,
                                      K=body.model.K if pressure is not None else None)
    k = TipK()
    if sif_method == "fit":
        l_load = loaded_length(ci, end) if ci is not None else float("nan")
        if radii is None and (ci is None or h_tip is None):
            raise ParameterError("radii", None, "(r_in, r_out), or the interface ci and h_tip")
        r_in, r_out = fit_radii(l_load, h_tip or 0.0, (d_boundary, d_contact), cap=0.9, radii=radii)
        extra = {}
        if finite:
            r_max = min(0.9 * float(d_boundary), 0.9 * float(d_contact))
            if radii is None:
                r_in, r_out, g = small_strain_ring(body.skmesh, grad, pos, r_in, r_out, r_max, strain_limit)
            else:
                g = _ring_gradient(body.skmesh, grad, np.asarray(pos, float), r_in, r_out)
            extra = {"grad_max": g}
        k = tip_k("fit", basis or _vector_basis(body), u_body[:body.model.n_u], mat, pos, direction, path.points,
                  end, radii=(r_in, r_out))
        if info is not None:
            f = k.fit
            trusted, why = fit_trusted(r_in, l_load, h_tip or 0.0) if radii is None else (True, "")
            info.update(r_in=r_in, r_out=r_out, l_load=l_load, T=f.T, residual=f.residual, points=f.points,
                        d_boundary=d_boundary, d_contact=d_contact, trusted=trusted, untrusted_why=why, **extra)
    return tip_state(pos, direction, mat, K_I=k.K_I, K_II=k.K_II, mesh=body.skmesh, stress=stress,
                     T=None if k.fit is None else k.fit.T, fields=sampler)


def read_tip(model: ContactModel, body_index: int, body: Any, u_body: np.ndarray, path: Any, end: int,
             ci: Any, *, criteria: dict, others: dict, sif_method: str, radii: tuple[float, float] | None,
             domain: Any, strain_limit: float, pre: dict, fit_required: bool = True, zone: bool = False
             ) -> tuple[TipState, dict, dict, dict]:
    """The state at the cohesive tip ``path.tip(end)`` and the criteria's kinks on it (one insertion).

    Parameters
    ----------
    model, body_index, body, u_body
        The contact model, the growing body's index, the body and its displacement.
    path : CrackPath
        The growing crack's path.
    end : int
    ci : BodyCohesive
        The crack's cohesive interface in the body.
    criteria : dict
        ``{name: criterion}`` of the run's reading (the driving one first).
    others : dict
        The driving criterion made for the other reading (``{"energy": c}`` or
        ``{"williams": c}``), evaluated for the record; empty without a fit.
    sif_method, radii, strain_limit
        As for :func:`body_tip_state`.
    domain : Domain or None
        The body's outline (the fit's annulus stays clear of it).
    pre : dict
        :func:`body_fields` of the body.
    fit_required : bool
        Whether the driving reading is the fit's (``"williams"``). When it is not, a fit that fails
        is recorded (``fit["failed"]``, the reason; no K) and the criteria read the sampled fields.
    zone : bool
        Whether the criteria read the applied ``K`` of the cohesive zone (the reading ``"zone"``:
        :func:`body_zone_k` plus :func:`body_residual_k`) instead of the fit's; the fit, if made,
        is then for the record (``others``).

    Returns
    -------
    (tip, thetas, others, fit)
        The tip state, the kink of every criterion, the other reading's kink, the fit's record
        (with ``zone_K_I``, ``zone_K_II``, ``zone_length`` and ``zone_segments`` of the zone's
        tractions, :func:`body_zone_k`, and ``zone_tip_K_I``, ``zone_tip_K_II``, ``zone_tip_radius``
        of the singular part left at the tip, :func:`body_residual_k`, when ``zone``: the
        criteria read their sum).

    Raises
    ------
    FitFailed
        When the Williams fit fails and it drives (``fit_required``; the caller stops the run).
    """
    fit: dict = {}
    pos0, _ = path.tip(end)
    if sif_method == "fit":
        d_b = math.inf if domain is None else float(domain.distance_to_boundary(np.asarray(pos0, float)[None])[0])
        try:
            tip = body_tip_state(body, u_body, path, end, sif_method="fit", radii=radii, ci=ci,
                                 h_tip=float(getattr(body.mesh, "h_tip", 0.0) or 0.0), d_boundary=d_b,
                                 d_contact=contact_distance(model, body_index, pos0), info=fit,
                                 strain_limit=strain_limit, **pre)
        except Exception as exc:
            if fit_required:
                raise FitFailed(str(exc)) from exc
            fit.clear()
            fit.update(failed=str(exc), trusted=False, untrusted_why=f"the fit failed: {exc}")
            tip = body_tip_state(body, u_body, path, end, strain_limit=strain_limit, **pre)
            others = {}  # no K: the other (Williams) reading has nothing to read
        else:
            fit.update(K_I=tip.K_I, K_II=tip.K_II)
    else:
        tip = body_tip_state(body, u_body, path, end, strain_limit=strain_limit, **pre)
    alt = {n: kink(c, tip) for n, c in others.items()}
    if zone:
        zk = body_zone_k(ci, u_body, end)
        rk = body_residual_k(body, u_body, ci, end, d_contact=contact_distance(model, body_index, pos0),
                             pressure=pre.get("pressure"))
        trusted, why = zone_trusted(zk, rk, tip_element_size(body.mesh, tip_info(body.mesh, ci.spec.crack, end)),
                                    float(path.length))
        fit.update(zone_K_I=zk.K_I, zone_K_II=zk.K_II, zone_length=zk.loaded_length, zone_segments=zk.segments,
                   zone_tip_K_I=rk.K_I, zone_tip_K_II=rk.K_II, zone_tip_radius=rk.radius, zone_trusted=trusted,
                   zone_untrusted_why=why)
        tip = dataclasses.replace(tip, K_I=zk.K_I + rk.K_I, K_II=zk.K_II + rk.K_II, J=None, T=None)
    thetas = {n: kink(c, tip) for n, c in criteria.items()}
    return tip, thetas, alt, fit


def kinks_at_new_tips(model: ContactModel, body_index: int, body: Any, u_body: np.ndarray, tips: list, *,
                      criterion: Any, sif_method: str, radii: tuple[float, float] | None, domain: Any,
                      strain_limit: float, zone: bool) -> list[tuple[float, str]]:
    """The driving criterion's kink at tips just inserted, in the re-equilibrated state (a record).

    Zero on a path that keeps local symmetry: what a segment leaves at its own end, before the load
    changes it. A reading that fails gives ``nan`` and the reason (the run does not depend on it).

    Parameters
    ----------
    model, body_index, body, u_body
        As for :func:`read_tip`.
    tips : list of (CrackPath, int, BodyCohesive)
        The path, end and cohesive interface of every new tip.
    criterion
        The driving criterion.
    sif_method, radii, domain, strain_limit, zone
        As for :func:`read_tip`.

    Returns
    -------
    list of (float, str)
        The kink (rad) and ``""``, or ``nan`` and why the reading failed.
    """
    fields = body_fields(body, u_body)
    out = []
    for path, end, ci in tips:
        try:
            _, th, _, _ = read_tip(model, body_index, body, u_body, path, end, ci, criteria={"driving": criterion},
                                   others={}, sif_method=sif_method, radii=radii, domain=domain,
                                   strain_limit=strain_limit, pre=fields, fit_required=False, zone=zone)
            out.append((float(th["driving"]), ""))
        except (ArithmeticError, ValueError, CrackkitError) as exc:
            out.append((math.nan, str(exc)))
    return out
