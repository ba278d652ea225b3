"""What a problem is: declared parameters, a body, cracks, a material and loads.

A problem plug-in is a class with a ``name``, a ``parameters`` table of
:class:`Param` (the keys users set with ``--set key=value``) and methods
that describe the model. The core does the rest: meshing, solving, SIFs,
growth. Subclass :class:`Problem` to get parameter validation for free::

    class Plate(Problem):
        name = "plate"
        parameters = {**Problem.elastic_parameters(), "W": Param(1.0, gt=0, doc="width")}

        def domain(self): ...
        def cracks(self): ...
        def boundary_conditions(self): ...

Material selection: :meth:`Problem.elastic_parameters` (or
:meth:`Problem.material_parameters` for a problem that declares its elastic
constants itself) makes ``material`` (any registered material name, default
``"linear-elastic"``), ``large_deformation`` and ``formulation`` parameters of
the problem, and a problem then also accepts the constructor parameters of the
chosen material (``mu``, ``K``, ``c01_fraction``, ...) as parameters, so that
``--set material=neo-hookean --set mu=1 --set K=100`` works for every
problem. A subclass that declares neither and does not override
:meth:`Problem.material` gets the selection keys added automatically.
"""
from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from typing import Any, Callable, Sequence
import difflib

from ..errors import ParameterError, ProblemError, did_you_mean
from ..fem.bc import Displacement, PointForce, Traction  # noqa: F401  (public: problem authors import them here)
from ..geometry import CrackPath, Domain
from ..registry import constructor_parameters, installed_components as components
from ..validate import boolean, choice, integer, number
from ..continuum.model import resolve_material
from ..materials.linear_elastic import LinearElastic

# --- parameters ----------------------------------------------------------------


@dataclass(frozen=True)
class Param:
    """A declared problem parameter.

    Parameters
    ----------
    default : Any
        Default value (its type sets the kind unless ``kind`` is given).
    doc : str
        One line for ``crackkit plugins`` and the docs.
    gt, ge, lt, le : float, optional
        Bounds for numbers.
    choices : sequence of str, optional
        Allowed strings.
    kind : {"float", "int", "str", "bool"}, optional
    optional : bool
        ``None`` is allowed (meaning "derive it").
    """

    default: Any
    doc: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    choices: Sequence[str] | None = None
    kind: str | None = None
    optional: bool = False

    def coerce(self, key: str, value: Any) -> Any:
        """Validate and convert ``value`` (strings from the command line included)."""
        if value is None or (isinstance(value, str) and value.lower() in ("none", "auto") and self.optional):
            if self.optional:
                return None
            raise ParameterError(key, value, "a value is required")
        kind = self.kind or _kind_of(self.default)
        if self.choices is not None:
            return choice(key, str(value), self.choices)
        if kind == "bool":
            return boolean(key, value)
        if kind == "int":
            return integer(key, value, ge=None if self.ge is None else int(self.ge))
        if kind == "float":
            return number(key, value, gt=self.gt, ge=self.ge, lt=self.lt, le=self.le)
        return str(value)


def _kind_of(v: Any) -> str:
    if isinstance(v, bool):
        return "bool"
    if isinstance(v, int):
        return "int"
    if isinstance(v, float):
        return "float"
    return "str"


# --- the problem base class ----------------------------------------------------------


class Problem:
    """Base class of problems; validates parameters declared in ``parameters``.

    Subclasses define :meth:`domain` (or :meth:`base_domain`), :meth:`cracks`
    (or :meth:`base_cracks`) and :meth:`boundary_conditions`, and what their
    analysis requires (:mod:`crackkit.protocols`: ``cohesive_cracks()`` and
    ``cohesive_law()`` for ``cohesive``, ``contact_setup()`` for ``contact``,
    ...); :meth:`material` builds the material selected by the parameter
    ``material`` (default ``linear-elastic``, from ``E``, ``nu``, ``plane``).
    The optional hooks of the analyses (``load_measure``, ``force_measure``,
    ``reference``, ``contact_summary``, ...) have their defaults here; a
    required method that is missing fails with one
    :class:`~crackkit.errors.ProblemError` naming it.

    Parameters
    ----------
    **params
        Values of the declared parameters (strings from the command line are
        converted), plus the constructor parameters of the selected material
        that are not problem parameters (``mu``, ``K``, ...).

    Raises
    ------
    ParameterError
        For an unknown key (naming it and listing the allowed keys, the chosen
        material's included), a bad value, an unknown material name, or a
        material that cannot be built from the given constants.
    """

    name = "problem"
    description = ""
    source = ""
    parameters: dict[str, Param] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        # every problem with the default material() selects its material by name
        params = cls.__dict__.get("parameters")
        if (params is not None and "material" not in params
                and getattr(cls, "material", None) is Problem.material):
            cls.parameters = {**params, **Problem.material_parameters()}

    def __init__(self, **params: Any):
        allowed = self.parameters
        unknown = {k: v for k, v in params.items() if k not in allowed}
        self.params: dict[str, Any] = {}
        selects = "material" in allowed
        if unknown and not selects:
            key = next(iter(unknown))
            raise ParameterError(key, unknown[key], f"{did_you_mean(key, allowed)}problem {self.name!r} has "
                                 f"the parameters {', '.join(sorted(allowed))}")
        for key, spec in allowed.items():
            raw = params.get(key, spec.default)
            self.params[key] = spec.coerce(key, raw) if (raw is not None or not spec.optional) else None
        self.material_params: dict[str, Any] = {}
        self._material = None
        if selects:
            self._select_material(unknown, explicit={k for k in params if k in allowed})
        self.check()

    def __getattr__(self, key: str) -> Any:
        params = self.__dict__.get("params")
        if params is not None and key in params:
            return params[key]
        raise AttributeError(key)

    # -- material selection -------------------------------------------------------
    def _select_material(self, extra: dict[str, Any], explicit: set[str]) -> None:
        """Build the selected material from the problem's constants and the ``extra`` keys.

        ``E``, ``nu`` (and ``plane``) of the problem are passed to the material
        when its constructor takes them. When an alternative set of constants is
        given (material keys whose default is None, like ``mu`` and ``K``) the
        problem's ``E``, ``nu`` are left out unless they were set explicitly; the
        problem's ``E``, ``nu`` then report the material's small-strain values.
        """
        reg = components().materials
        mname = self.params["material"]
        if mname not in reg:
            close = difflib.get_close_matches(str(mname), reg.names(), n=1, cutoff=0.5)
            hint = f" (did you mean {close[0]!r}?)" if close else ""
            raise ParameterError("material", mname,
                                 "a registered material, one of " + ", ".join(reg.names()) + hint)
        cls = reg.get(mname)
        sig = constructor_parameters(cls)  # None: takes **kwargs
        own = [k for k in self.parameters if k not in _SELECTION_KEYS]
        for key, value in extra.items():
            if sig is not None and key not in sig:
                mat_keys = sorted(k for k in sig if k not in own)
                also = (f"; material {mname!r} also takes {', '.join(mat_keys)}" if mat_keys
                        else f"; material {mname!r} takes no further parameters")
                raise ParameterError(key, value, f"{did_you_mean(key, [*self.parameters, *sig])}problem "
                                     f"{self.name!r} has the parameters {', '.join(sorted(self.parameters))}{also}")
        for k in ("mu", "K"):  # shear and bulk moduli are positive (checked before a missing partner)
            if k in extra and sig is not None and k in sig:
                number(k, extra[k], gt=0.0)
        extra = {k: _coerce_material_value(k, v, None if sig is None else sig[k]) for k, v in extra.items()}
        shared = [k for k in ("E", "nu", "plane") if k in own and (sig is None or k in sig)]
        alternative = [k for k in extra if sig is not None and sig[k] is None]
        if "plane" in own and "plane" not in shared:
            mplane = getattr(cls, "plane", "strain")
            if self.params["plane"] != mplane:
                raise ParameterError("plane", self.params["plane"],
                                     f"{mplane!r} with material {mname!r}, which is plane {mplane} "
                                     f"only (set plane={mplane})")
        kwargs = dict(extra)
        for k in shared:
            if not (alternative and k in ("E", "nu") and k not in explicit):
                kwargs[k] = self.params[k]
        given = [k for k in ("E", "nu") if k in kwargs]
        material = None
        if alternative and given:
            # E/nu set together with, say, mu and K: accepted when they agree (a problem
            # rebuilt from its own params); otherwise the material reports both sets
            alone = _build_material(cls, mname, {k: v for k, v in kwargs.items() if k not in given})
            lin = alone.linearized()
            if all(math.isclose(float(getattr(lin, k, math.nan)), float(kwargs[k]), rel_tol=1e-9, abs_tol=1e-12)
                   for k in given):
                material = alone
        if material is None:
            material = _build_material(cls, mname, kwargs)
        lin = material.linearized()
        if alternative:
            for k in ("E", "nu"):
                if k in own and isinstance(getattr(lin, k, None), (int, float)):
                    self.params[k] = float(getattr(lin, k))
        if self.params.get("large_deformation"):
            resolve_material(material, True)  # refuses what finite strain cannot use, naming the key
        self.material_params = extra
        self.params.update(extra)
        self._material = material

    # -- hooks for subclasses ---------------------------------------------------
    def check(self) -> None:
        """Cross-parameter validation (raise ParameterError)."""

    def domain(self) -> Domain:
        """The body: :meth:`base_domain` unless a subclass defines it (``MirrorMixin`` mirrors it)."""
        return self.base_domain()

    def base_domain(self) -> Domain:
        """The body before any mirroring; define it, or :meth:`domain`.

        Raises
        ------
        ProblemError
            One line naming what to define, when the problem defines neither.
        """
        raise ProblemError(f"problem {self.name!r} ({type(self).__name__}) defines no body: define "
                           "domain() -> Domain (or base_domain(), as the built-in problems do)")

    def cracks(self) -> list[CrackPath]:
        """The initial cracks: :meth:`base_cracks` unless a subclass defines it."""
        return self.base_cracks()

    def base_cracks(self) -> list[CrackPath]:
        """The initial cracks before any mirroring (default: none)."""
        return []

    def boundary_conditions(self) -> list:
        return []

    # -- optional hooks of the analyses (crackkit.protocols): the defaults ---------
    #: The analysis that ``crackkit run`` runs (a registered name, see ``crackkit plugins``).
    analysis: str = "lefm-growth"
    #: ``cohesive``: the beam-theory force after the peak as a function of the opening, or None.
    propagation_force: Callable[..., Any] | None = None
    #: ``contact-growth``: the name of the body whose cracks grow (None: the first body with cohesive interfaces).
    growing_body: str | None = None

    def load_measure(self, solution: Any) -> tuple[float, float] | None:
        """``lefm-growth``: the force and displacement at the nominal load (None: no force record)."""
        return None

    def reference_K(self) -> tuple[float, float] | None:
        """``crackkit sif``: the handbook ``(K_I, K_II)`` at the nominal load (None: no reference)."""
        return None

    def reference_validity(self) -> str:
        """``crackkit sif``: why the reference does not hold for these parameters (``""``: it holds)."""
        return ""

    @property
    def thickness(self) -> float:
        """``cohesive``: the out-of-plane thickness (the parameter ``thickness``, default 1)."""
        return float(self.params.get("thickness", 1.0))

    def force_measure(self) -> tuple[str, int] | None:
        """``cohesive``: ``(boundary, component)`` whose reaction is the reported force (None: the norm)."""
        return None

    def displacement_measure(self, lam: float) -> float:
        """``cohesive``: the displacement reported at load parameter ``lam`` (default ``lam``)."""
        return lam

    def reference(self) -> dict:
        """``cohesive``: reference figures for ``summary.json`` and the plots (default none)."""
        return {}

    def default_sif_radius(self) -> float | None:
        """``cohesive``: the interaction-integral radius at a cohesive tip (None: the analysis's rule)."""
        return None

    def continuum_mesh(self) -> tuple[Any, dict[str, int]] | None:
        """``static``: ``(skfem mesh with named boundaries, {point: vertex})``, or None for the gmsh mesh."""
        return None

    def static_summary(self, result: Any) -> dict:
        """``static``: the problem's own figures for ``summary.json`` (default none)."""
        return {}

    def contact_summary(self, result: Any) -> dict:
        """``contact``, ``contact-growth``: the problem's own figures for ``summary.json`` (default none)."""
        return {}

    def contact_force(self, model: Any) -> float:
        """``contact-growth``: the force of the record (default nan: none)."""
        return math.nan

    def contact_displacement(self, t: float) -> float:
        """``contact-growth``: the displacement of the record at pseudo-time ``t`` (default ``t``)."""
        return t

    def contact_columns(self, model: Any, x: Any, t: float) -> dict:
        """``contact-growth``: the problem's own columns of every history row at the state ``x``, ``t`` (default none).

        Parameters
        ----------
        model : ContactModel
            The contact model of the row (its contact points evaluated at ``x``).
        x : ndarray
            The converged state (all bodies' dofs, ``model.mb.offsets``).
        t : float
            The pseudo-time.

        Returns
        -------
        dict
            ``{column: float}``, the same keys at every row; they must not clash with the
            analysis's own columns.
        """
        return {}

    def broken_length(self, body: Any) -> float:
        """``contact-growth``: the fully broken length of ``body``'s cohesive interfaces."""
        return float(sum(ci.broken_length() for ci in body.interfaces))

    def material(self):
        """The selected material (``linear-elastic`` from ``E``, ``nu``, ``plane`` by default).

        Built and validated once, on construction; a finite-strain material is
        returned as such (the solvers linearise it when ``large_deformation``
        is false).
        """
        material = self.__dict__.get("_material")
        if material is not None:
            return material

        return LinearElastic(self.params["E"], self.params["nu"], self.params["plane"])

    def mesh_controls(self) -> dict:
        """Keyword arguments of :func:`crackkit.mesh.build_mesh` (``h``, ``h_tip``, ...)."""
        return {"h": self.params["h"], "h_tip": self.params["h_tip"]}

    @property
    def size(self) -> float:
        """Characteristic size of the specimen (for relative tolerances, ``da``)."""
        return self.domain().size

    def mirrored(self) -> "Problem":  # pragma: no cover - optional
        raise NotImplementedError(f"problem {self.name!r} has no mirror image")

    # -- shared parameter sets -----------------------------------------------------
    @staticmethod
    def elastic_parameters(E: float = 1.0, nu: float = 0.3, plane: str = "strain",
                           material: str = "linear-elastic") -> dict[str, Param]:
        """``E``, ``nu``, ``plane`` and the material selection (:meth:`material_parameters`)."""
        return {
            "E": Param(float(E), "Young's modulus", gt=0.0),
            "nu": Param(float(nu), "Poisson's ratio", gt=-1.0, lt=0.5),
            "plane": Param(plane, "plane strain or plane stress", choices=("strain", "stress")),
            **Problem.material_parameters(material),
        }

    @staticmethod
    def material_parameters(material: str = "linear-elastic", large_deformation: bool = False,
                            formulation: str = "auto") -> dict[str, Param]:
        """``material``, ``large_deformation`` and ``formulation``.

        With these a problem also accepts the chosen material's constructor
        parameters (see the class docstring).
        """
        return {
            "material": Param(str(material), "material model: any registered material name", kind="str"),
            "large_deformation": Param(bool(large_deformation),
                                       "finite strain (total Lagrangian, Newton load stepping)"),
            "formulation": Param(formulation, "displacement or mixed u-p (auto: mixed for nu > 0.45)",
                                 choices=("auto", "displacement", "mixed")),
        }

    @staticmethod
    def mesh_parameters(h: float, h_tip: float) -> dict[str, Param]:
        return {
            "h": Param(float(h), "element size away from the crack tips", gt=0.0),
            "h_tip": Param(float(h_tip), "element size at the crack tips", gt=0.0),
        }

    def describe(self) -> dict:
        return {"name": self.name, "description": self.description, "source": self.source,
                "parameters": {k: {"default": p.default, "doc": p.doc} for k, p in self.parameters.items()}}


#: The material-selection keys (not passed to the material's constructor).
_SELECTION_KEYS = ("material", "large_deformation", "formulation")

_NO_DEFAULT = inspect.Parameter.empty


def _coerce_material_value(key: str, value: Any, default: Any) -> Any:
    """Convert a command-line string to the kind of the constructor default (numbers if unknown)."""
    if not isinstance(value, str):
        return value
    if isinstance(default, bool):
        return boolean(key, value)
    if isinstance(default, int):
        return integer(key, value)
    if isinstance(default, float) or default is None or default is _NO_DEFAULT:
        try:
            return float(value)
        except ValueError:
            if isinstance(default, float):
                return number(key, value)  # raises, naming the key
            return value
    return value


def _build_material(cls: type, name: str, kwargs: dict[str, Any]) -> Any:
    sig = constructor_parameters(cls)
    if sig is not None:
        for k, d in sig.items():
            if d is _NO_DEFAULT and k not in kwargs:
                raise ParameterError(k, None, f"a value: material {name!r} needs it (--set {k}=...)")
    try:
        return cls(**kwargs)
    except ParameterError:
        raise
    except (TypeError, ValueError) as exc:
        raise ParameterError("material", name, f"a material built from {kwargs}: {exc}") from None
