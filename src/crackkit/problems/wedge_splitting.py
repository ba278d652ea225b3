"""Wedge splitting: a rigid wedge pushed into a grooved, pre-cracked block with a cohesive ligament.

The smallest version of the needle problem that has all of its energy terms
(``W_ext = U_S + U_coh + U_G + U_f``): a symmetric rigid wedge is pushed down
into the V-groove at the top of an elastic block, Coulomb friction acts
between wedge and groove faces, and the crack that runs from the groove's
apex down the symmetry line opens a cohesive zone ahead of its traction-free
part. Not a built-in problem yet (``WedgeSplitting(...).contact_setup()``
gives the :class:`~crackkit.contact.solver.ContactSetup`).
"""
from __future__ import annotations

import math

import numpy as np
import skfem

from ..errors import ParameterError
from .base import Param, Problem
from ..registry import installed_components as components, parameter_names
from ..geometry import Domain, Line
from ..mesh import build_mesh
from ..materials import LinearElastic, NeoHookean
from ..contact import Body, Fix, PairSpec, RigidSurface
from ..contact.cohesive import CohesiveSpec
from ..contact.solver import ContactSetup

__all__ = ["WedgeSplitting", "mirrored_mesh"]


def mirrored_mesh(half: object, crack_y: tuple[float, float], tol: float = 1e-9):
    """Mirror a half mesh ``x >= 0`` about ``x = 0``; nodes on the crack stay apart.

    Parameters
    ----------
    half : skfem.MeshTri1 or CrackMesh
        Triangles of the right half; the symmetry line is ``x = 0``.
    crack_y : (float, float)
        The crack on the symmetry line, ``y_tip <= y <= y_mouth``: its nodes are
        duplicated (two faces) except the tip; the other nodes on ``x = 0`` are shared.
    tol : float
        Relative tolerance on coordinates.

    Returns
    -------
    mesh : skfem.MeshTri1
        Full mesh (element ``e`` of the left half, ``M + e``, is the mirror of
        element ``e``, vertices ``[0, 2, 1]``), without names; see
        :func:`_name_boundaries`.
    mirror : ndarray of int
        Vertex ``k`` of the right half has its mirror image at ``mirror[k]``.
    """
    m = getattr(half, "mesh", half)
    p, t = m.p, m.t
    scale = float(np.max(np.abs(p)))
    on_axis = np.abs(p[0]) <= tol * scale
    y_tip, y_mouth = crack_y
    shared = on_axis & (p[1] <= y_tip + tol * scale)
    n = p.shape[1]
    mirror = np.arange(n)
    own = np.nonzero(~shared)[0]
    mirror[own] = n + np.arange(own.size)
    pm = p[:, own] * np.array([[-1.0], [1.0]])
    P = np.hstack([p, pm])
    T = np.hstack([t, mirror[t][[0, 2, 1]]])
    return skfem.MeshTri(P, T, sort_t=False), mirror


class WedgeSplitting(Problem):
    """Symmetric rigid wedge splitting a pre-cracked elastic block through a cohesive ligament.

    Geometry (per unit thickness): the block ``-W/2 <= x <= W/2``,
    ``0 <= y <= H`` has at the middle of its top a groove of depth
    ``groove_depth``: two *load faces* of height ``load_face`` inclined at the
    wedge's ``half_angle`` (alpha) to the vertical, which the wedge bears on,
    then a slot of half-width ``slot`` with vertical walls and a flat
    bottom. From the middle of the slot bottom ``(0, H - groove_depth)`` a crack runs
    down the symmetry line: a traction-free pre-crack of length ``a0``, then a
    cohesive ligament of length ``ligament`` (law ``law``, ``Gc``,
    ``sigma_max``, ``K0``); below it the block is intact. The mesh is built on
    the right half and mirrored, so it is exactly symmetric.

    The rigid wedge's flanks lie on the load faces at ``t = 0`` and run on
    past both their ends; its tip is blunt (flat, ``tip_clearance`` above the
    slot bottom, inside the slot), so that only the straight flanks touch, on
    the load faces (conforming contact, linear from the first touch). With a
    V-groove of the wedge's angle all the way down, the arms' rotation
    presses the groove's lower part hardest and the contact ends up at the
    wedge's blunt corner, a convex master corner that the slave points slide
    round, where the penalty energy is not smooth (measured: 1.6 % energy
    error); hence the load faces. It moves down by ``travel * t``
    (displacement control, ``0 <= t <= 1``). Coulomb friction ``mu`` acts on
    the load faces, the slot walls and the top (the gel's surfaces are the
    slave, the wedge the master, as for the needle). The slot bottom and the
    crack faces are not contact surfaces: the blunt tip stays
    ``tip_clearance - travel`` above them, and with them in the pair a wild
    first Newton iterate once found a spurious equilibrium with the slot
    bottom lifted onto the tip. The block rests on
    rollers along its bottom, ``u_x = 0`` at the bottom middle.

    Statics of the wedge
    --------------------
    On the right flank (outward normal of the wedge ``n = (cos a, -sin a)``,
    upward tangent ``s = (sin a, cos a)``) the wedge pushes the block with the
    normal force ``N`` and, since the wedge moves down relative to the faces,
    friction drags the faces down along it with ``T``:
    ``F = N n - T s``, i.e. ``H = N cos a - T sin a`` (outward) and
    ``V = N sin a + T cos a`` (down). The push on the wedge is the sum over
    both flanks, ``P = 2 V``. With ``T = N tan(phi)`` (``tan(phi) = T / N``,
    ``= mu`` when every point slips)::

        H / P = (cos a - tan(phi) sin a) / (2 (sin a + tan(phi) cos a)) = 1 / (2 tan(a + phi)),

    exact for a rigid wedge of straight flanks whatever the pressure
    distribution, provided all contact points lie on the flanks (the blunt
    tip never touches) and slip in the same sense. ``mu = 0``:
    ``H = P / (2 tan a)``.

    Parameters
    ----------
    See ``parameters``.
    """

    name = "wedge-splitting"
    analysis = "contact"
    description = "rigid wedge splitting a grooved block: friction + cohesive ligament (verification)"
    source = "statics of a wedge: H = P / (2 tan(alpha + phi)); energy balance W = U_S + U_coh + U_G + U_f"
    parameters = {
        "W": Param(2.0, "block width", gt=0.0),
        "H": Param(3.0, "block height", gt=0.0),
        "groove_depth": Param(0.3, "depth of the groove (load faces and slot) at the top", gt=0.0),
        "half_angle": Param(15.0, "half-angle alpha of the wedge (and of the load faces), degrees", gt=0.0,
                            lt=60.0),
        "slot": Param(0.05, "half-width of the slot below the load faces", gt=0.0),
        "load_face": Param(0.1, "height of the load faces at the top of the groove", gt=0.0),
        "a0": Param(0.3, "traction-free pre-crack below the groove apex", gt=0.0),
        "ligament": Param(1.6, "cohesive ligament below the pre-crack", gt=0.0),
        **Problem.elastic_parameters(E=1000.0, nu=0.3, plane="strain"),
        "Gc": Param(0.025, "fracture energy of the ligament", gt=0.0),
        "sigma_max": Param(7.0, "cohesive strength", gt=0.0),
        "K0": Param(None, "initial cohesive stiffness (default 25 E / W)", gt=0.0, kind="float", optional=True),
        "law": Param("bilinear", "traction-separation law (registered name)"),
        "mu": Param(0.3, "friction coefficient wedge / gel", ge=0.0),
        "travel": Param(0.14, "downward travel of the wedge at t = 1", gt=0.0),
        "tip_clearance": Param(0.15, "height of the blunt wedge tip above the slot bottom", gt=0.0),
        "h": Param(0.4, "bulk element size", gt=0.0),
        "h_cohesive": Param(0.025, "element size along the crack", gt=0.0),
        "growth": Param(0.5, "mesh grading (size per distance)", gt=0.0),
        "element": Param("P1", "displacement element", choices=("P1", "P2")),
        "penalty_factor": Param(10.0, "contact penalty eps_N = factor E' / h (with 100 the first Newton step "
                                "near the slot corner was 30 times too long)", gt=0.0),
        "large_deformation": Param(False, "finite strain (total Lagrangian, neo-Hookean bulk, current-frame "
                                   "cohesive openings)"),
        "steps": Param(12, "increments of the wedge travel", ge=1),
    }

    def check(self) -> None:
        xc, yc = self.groove_corner()
        if not self.load_face < self.groove_depth:
            raise ParameterError("load_face", self.load_face, f"< groove_depth = {self.groove_depth:g}")
        if not xc + self.load_face * math.tan(self.alpha) < 0.5 * self.W:
            raise ParameterError("slot", self.slot, "a groove narrower than the block")
        if not self.groove_depth + self.a0 + self.ligament < self.H:
            raise ParameterError("ligament", self.ligament, f"groove_depth + a0 + ligament < H = {self.H:g} "
                                 "(the crack must end inside the block)")
        lo = self.y_mouth + self.tip_clearance
        if not (lo < yc and xc - (yc - lo) * math.tan(self.alpha) > 0.0):
            hi = self.groove_depth - self.load_face
            raise ParameterError("tip_clearance", self.tip_clearance,
                                 "a blunt tip inside the slot, above where the flanks meet: between "
                                 f"{max(hi - xc / math.tan(self.alpha), 0.0):.4g} and {hi:.4g}")
        if not self.travel < self.tip_clearance:
            raise ParameterError("travel", self.travel, f"< tip_clearance = {self.tip_clearance:g} (the blunt "
                                 "tip must not reach the slot bottom)")
        if not self.h_cohesive <= self.h:
            raise ParameterError("h_cohesive", self.h_cohesive, f"<= h = {self.h:g}")

        components().cohesive_laws.get(self.law)

    # -- geometry --------------------------------------------------------------------
    @property
    def alpha(self) -> float:
        return math.radians(self.half_angle)

    @property
    def y_mouth(self) -> float:
        """Height of the groove apex (the crack mouth)."""
        return self.H - self.groove_depth

    def groove_corner(self) -> tuple[float, float]:
        """Lower end of the right load face (top of the slot wall)."""
        return self.slot, self.H - self.load_face

    @property
    def y_precrack_tip(self) -> float:
        return self.y_mouth - self.a0

    @property
    def y_tip(self) -> float:
        """End of the cohesive ligament (the mesh's crack tip)."""
        return self.y_precrack_tip - self.ligament

    def half_domain(self):
        W2, H, ym, yp, yt = 0.5 * self.W, self.H, self.y_mouth, self.y_precrack_tip, self.y_tip
        xc, yc = self.groove_corner()
        b = xc + self.load_face * math.tan(self.alpha)
        pieces = (Line((0.0, 0.0), (W2, 0.0), "bottom"), Line((W2, 0.0), (W2, H), "right"),
                  Line((W2, H), (b, H), "top"), Line((b, H), (xc, yc), "load_right"),
                  Line((xc, yc), (xc, ym), "slot_right"), Line((xc, ym), (0.0, ym), "slot_bottom"),
                  Line((0.0, ym), (0.0, yp), "precrack"), Line((0.0, yp), (0.0, yt), "ligament"),
                  Line((0.0, yt), (0.0, 0.0), "axis"))
        return Domain(pieces)

    def crack_path(self) -> np.ndarray:
        """The crack from the mouth (groove apex) to the end of the ligament, (2, 2) points."""
        return np.array([[0.0, self.y_mouth], [0.0, self.y_tip]])

    def free_part(self) -> tuple:
        """Ends of the traction-free pre-crack."""
        return ((0.0, self.y_mouth), (0.0, self.y_precrack_tip))

    def mesh(self):
        """The full, exactly mirror-symmetric mesh with named boundaries.

        Names: ``bottom``, ``right``, ``left``, ``top``, ``load_right``,
        ``load_left`` (the faces the wedge bears on), ``groove_right``,
        ``groove_left`` (slot walls), ``slot_bottom``, ``crack0_plus`` (the face of the right half) and
        ``crack0_minus`` (left half), both along pre-crack and ligament.
        """
        hc = self.h_cohesive
        ys = np.arange(self.y_tip, self.y_mouth + 1e-12, 1.5 * hc)
        refine = [(0.0, float(y), hc, hc) for y in ys]
        xc, yc = self.groove_corner()
        b = xc + self.load_face * math.tan(self.alpha)
        n_lf = max(int(math.ceil(self.load_face / (1.5 * hc))), 1)
        refine += [(xc + s * (b - xc), yc + s * (self.H - yc), hc, hc) for s in np.linspace(0.0, 1.0, n_lf + 1)]
        half = build_mesh(self.half_domain(), [], h=self.h, h_tip=hc, refine=refine, growth=self.growth)
        mesh, mirror = mirrored_mesh(half, (self.y_tip, self.y_mouth))
        self._mirror = mirror
        self._n_half_elements = half.mesh.t.shape[1]
        return self._name_boundaries(mesh)

    def _name_boundaries(self, mesh):
        a, W2, H, ym, yt = self.alpha, 0.5 * self.W, self.H, self.y_mouth, self.y_tip
        f = mesh.boundary_facets()
        mid = mesh.p[:, mesh.facets[:, f]].mean(axis=1)
        cen = mesh.p[:, mesh.t[:, mesh.f2t[0, f]]].mean(axis=1)
        tol = 1e-7 * max(self.W, self.H)
        x, y = mid
        xc, yc = self.groove_corner()
        groove = (y > ym - tol) & (y < yc + tol) & (np.abs(np.abs(x) - xc) < tol)
        slot_bottom = (np.abs(y - ym) < tol) & (np.abs(x) < xc + tol)
        load = (y > yc - tol) & (np.abs(np.abs(x) - xc - (y - yc) * math.tan(a)) < tol)
        axis = (np.abs(x) < tol) & (y > yt - tol) & (y < ym - tol)
        names = {"bottom": np.abs(y) < tol, "top": (np.abs(y - H) < tol), "right": np.abs(x - W2) < tol,
                 "left": np.abs(x + W2) < tol, "groove_right": groove & (x > 0), "groove_left": groove & (x < 0),
                 "load_right": load & (x > 0), "load_left": load & (x < 0), "slot_bottom": slot_bottom,
                 "crack0_plus": axis & (cen[0] > 0), "crack0_minus": axis & (cen[0] < 0)}
        named = np.zeros(f.size, bool)
        for v in names.values():
            named |= v
        if not named.all():
            raise ParameterError("mesh", int((~named).sum()), "every boundary facet named (a facet was missed)")
        return mesh.with_boundaries({k: f[v] for k, v in names.items()})

    # -- model -----------------------------------------------------------------------
    def material(self):
        if self.large_deformation:
            return NeoHookean(E=self.E, nu=self.nu)
        return LinearElastic(self.E, self.nu, self.plane)

    def cohesive_law(self):
        """The ligament's law; ``K0`` defaults to ``25 E / W`` (onset opening ``sigma_max / K0``)."""
        cls = components().cohesive_laws.get(self.law)
        kw = {"Gc": self.Gc, "sigma_max": self.sigma_max}
        accepted = parameter_names(cls)
        if accepted is None or "K0" in accepted:
            kw["K0"] = self.K0 if self.K0 is not None else 25.0 * self.E / self.W
        return components().cohesive_laws.create(self.law, **kw)

    def wedge(self):
        """The rigid wedge polyline (blunt flat tip), moving down by ``travel * t``."""
        a, ym, H = self.alpha, self.y_mouth, self.H
        xc, yc = self.groove_corner()
        yf = ym + self.tip_clearance
        ytop = H + 2.0 * self.travel + 0.25 * self.groove_depth
        xf, xt = xc - (yc - yf) * math.tan(a), xc + (ytop - yc) * math.tan(a)
        pts = [(-xt, ytop), (-xf, yf), (xf, yf), (xt, ytop)]
        travel = self.travel
        return RigidSurface("wedge", pts, side="right", motion=lambda t: (0.0, -travel * min(max(t, 0.0), 1.0)))

    def contact_setup(self):
        mesh = self.mesh()
        tol = 1e-9 * max(self.W, self.H)
        centre = lambda x: (np.abs(x[0]) < tol) & (np.abs(x[1]) < tol)  # noqa: E731
        spec = CohesiveSpec(self.cohesive_law(), free=self.free_part(), path=self.crack_path())
        gel = Body("gel", mesh, self.material(), [Fix("bottom", uy=0.0), Fix(centre, ux=0.0)],
                   element=self.element, large_deformation=self.large_deformation, cohesive=spec)
        pair = PairSpec("gel", ["load_left", "load_right", "groove_left", "groove_right", "top"], "wedge",
                        mu=self.mu, penalty_factor=self.penalty_factor, name="wedge")
        return ContactSetup([gel], [pair], [self.wedge()], t_end=1.0, steps=self.steps)

    # -- measures --------------------------------------------------------------------
    def wedge_forces(self, pair) -> dict:
        """Forces the wedge exerts on the block: push ``P``, per-face ``H`` (outward), ``N``, ``T``.

        From the contact points of the last evaluation (``pair.last``): ``P``
        the total downward force, ``H_left``/``H_right`` the outward
        horizontal force on each half, ``N``/``T`` their normal and tangential
        resultants, and the relation of the docstring,
        ``H_ref = P / (2 tan(alpha + phi))`` with ``tan(phi) = T / N``.
        """
        pts = pair.last
        f = (pts.wj * pts.p)[:, None] * pts.normal - (pts.wj * pts.tau)[:, None] * pts.tangent
        left = pts.x[:, 0] < 0
        P = -float(f[:, 1].sum())
        HL, HR = -float(f[left, 0].sum()), float(f[~left, 0].sum())
        N = float(np.sum(pts.wj * pts.p))
        T = float(np.sum(pts.wj * np.abs(pts.tau)))
        phi = math.atan2(T, N)
        return {"P": P, "H_left": HL, "H_right": HR, "N": N, "T": T, "T_over_N": T / max(N, 1e-300),
                "H_ref": P / (2.0 * math.tan(self.alpha + phi)),
                "H_ref_mu": P / (2.0 * math.tan(self.alpha + math.atan(self.mu))),
                "active": int(np.sum(pts.p > 0)), "slipping": int(np.sum(pts.slip & (pts.p > 0)))}

    def contact_summary(self, result) -> dict:
        """Wedge forces, the statics check, cohesive energies and the broken length for ``summary.json``."""
        body = result.model.mb.bodies[0]
        f = self.wedge_forces(result.model.pairs[0])
        last = result.steps[-1]
        return {"push_force": f["P"], "splitting_force_left": f["H_left"], "splitting_force_right": f["H_right"],
                "splitting_force_reference": f["H_ref"],
                "statics_error": f["H_left"] / f["H_ref"] - 1.0 if f["H_ref"] else 0.0,
                "T_over_N": f["T_over_N"], "U_G": last.U_G, "U_coh": last.U_coh,
                "broken_length": self.broken_length(body), "Gc_times_broken_length": self.Gc * self.broken_length(body)}

    def mirror_dofs(self, body) -> tuple[np.ndarray, np.ndarray]:
        """Pairs ``(i, j)`` of local displacement dofs at mirror-image nodes (x of one = -x of the other).

        Found from the dof locations of the two halves' elements (element ``M + e``
        is the mirror of ``e``), so P2 edge dofs are included.
        """
        b = body.model.basis
        M = self._n_half_elements
        ed = np.asarray(b.element_dofs)  # scalar dofs per element
        right, left = ed[:, :M], ed[:, M:]
        loc = b.doflocs
        # match within each element pair by the mirrored location (vertex order differs)
        dr = loc[:, right]  # (2, ndof_el, M)
        dl = loc[:, left] * np.array([[-1.0], [1.0]])[:, :, None]
        d2 = ((dr[:, :, None, :] - dl[:, None, :, :]) ** 2).sum(axis=0)  # (a, b, M)
        j = np.argmin(d2, axis=1)  # left dof index for each right dof
        i_s = right.ravel()
        j_s = np.take_along_axis(left, j, axis=0).ravel()
        key, idx = np.unique(i_s, return_index=True)
        return key, j_s[idx]

    def broken_length(self, body) -> float:
        """Length of the fully broken ligament, with the front interpolated between points.

        The front is where the largest normal opening ``kappa_n`` reached
        (committed history) crosses the law's failure opening ``delta_c``,
        linearly between the quadrature points ordered along the path; without
        an envelope (``law.normal.delta_c``) the sum of the broken points' weights.
        """
        ci = body.interfaces[0]
        law = ci.law
        st = ci.interface.state
        dc = getattr(getattr(law, "normal", None), "delta_c", None)
        if dc is None or "kappa_n" not in st:
            return ci.broken_length()
        prof = ci.profile()
        s = prof["s"] - self.a0
        k = np.asarray(st["kappa_n"]).ravel()
        o = np.argsort(s, kind="stable")
        s, k = s[o], k[o]
        broken = k >= dc
        if not broken.any():
            return 0.0
        last = int(np.nonzero(broken)[0].max())
        if last + 1 >= s.size:
            return float(s[-1])
        k0, k1 = k[last], k[last + 1]
        frac = (k0 - dc) / (k0 - k1) if k0 > k1 else 0.0
        return float(s[last] + frac * (s[last + 1] - s[last]))
