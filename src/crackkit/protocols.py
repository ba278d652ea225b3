"""What a problem is, as the analyses see it: one typed protocol per analysis.

An analysis calls a few methods of its problem. Each protocol below lists
them: the **required** ones a problem must define, and the **optional
hooks**, whose defaults the :class:`~crackkit.problems.base.Problem` base
class provides (so an analysis calls them and never probes with
``hasattr``). A problem that subclasses ``Problem`` defines the required
methods only; any other object must define the optional hooks too.

* :class:`LefmProblem` (``lefm-growth``, ``crackkit sif``): ``domain()``,
  ``material()``, ``boundary_conditions()``, ``mesh_controls()``; hooks
  ``cracks()`` (``base_cracks()``, none), ``size`` (of the domain),
  ``load_measure(solution)`` (None), ``reference_K()`` (None),
  ``reference_validity()`` (``""``).
* :class:`CohesiveProblem` (``cohesive``): ``domain()``, ``cohesive_cracks()``,
  ``cohesive_law()``, ``material()``, ``boundary_conditions()``,
  ``mesh_controls()``; hooks ``thickness`` (1), ``force_measure()`` (None),
  ``displacement_measure(lam)`` (``lam``), ``reference()`` (``{}``),
  ``default_sif_radius()`` (None), ``propagation_force`` (None).
* :class:`StaticProblem` (``static``): ``material()``,
  ``boundary_conditions()``; hooks ``continuum_mesh()`` (None: the gmsh mesh
  of ``domain()``, ``cracks()``, ``mesh_controls()``),
  ``static_summary(result)`` (``{}``).
* :class:`ContactProblem` (``contact``): ``contact_setup()``; hook
  ``contact_summary(result)`` (``{}``).
* :class:`ContactGrowthProblem` (``contact-growth``): ``growing_cracks()``,
  ``contact_setup(cracks)``; hooks ``growing_body`` (None: the first body
  with cohesive interfaces), ``domain()`` (none: no stop at the boundary),
  ``contact_force(model)`` (nan), ``contact_displacement(t)`` (``t``),
  ``contact_columns(model, x, t)`` (``{}``: the problem's own history columns),
  ``broken_length(body)`` (of its interfaces), ``contact_summary(result)``
  (``{}``).

Every protocol starts from :class:`NamedProblem` (``name``, ``params``). They
are ``runtime_checkable``; :func:`require` is the check the analyses run
first, without calling anything (``isinstance`` on a runtime protocol
evaluates properties such as ``size``): a problem that lacks a member fails
with one :class:`~crackkit.errors.ProblemError` naming what to define.
"""
from __future__ import annotations

import inspect
from typing import TYPE_CHECKING, Any, Callable, Protocol, runtime_checkable

from .errors import ProblemError

if TYPE_CHECKING:  # annotations only
    import numpy as np

    from .cohesive.model import CohesiveCrack
    from .contact.solver import ContactModel, ContactSetup
    from .fracture.lefm import LinearSolution
    from .geometry import CrackPath, Domain
    from .materials.base import Material

__all__ = ["NamedProblem", "LefmProblem", "CohesiveProblem", "StaticProblem", "ContactProblem",
           "ContactGrowthProblem", "OPTIONAL_HOOKS", "members", "missing", "require"]


@runtime_checkable
class NamedProblem(Protocol):
    """What every analysis reads: the problem's ``name`` and its ``params`` (for ``summary.json``)."""

    name: str
    params: dict[str, Any]


@runtime_checkable
class LefmProblem(NamedProblem, Protocol):
    """A problem for ``lefm-growth`` (and ``crackkit sif``): a cracked linear-elastic body."""

    def domain(self) -> Domain: ...

    def material(self) -> Material: ...

    def boundary_conditions(self) -> list: ...

    def mesh_controls(self) -> dict: ...

    # -- optional hooks (defaults in Problem) --
    def cracks(self) -> list[CrackPath]: ...

    @property
    def size(self) -> float: ...

    def load_measure(self, solution: LinearSolution) -> tuple[float, float] | None: ...

    def reference_K(self) -> tuple[float, float] | None: ...

    def reference_validity(self) -> str: ...


@runtime_checkable
class CohesiveProblem(NamedProblem, Protocol):
    """A problem for ``cohesive``: a body with cohesive interfaces loaded under displacement control."""

    def domain(self) -> Domain: ...

    def cohesive_cracks(self) -> list[CohesiveCrack]: ...

    def cohesive_law(self) -> Any: ...

    def material(self) -> Material: ...

    def boundary_conditions(self) -> list: ...

    def mesh_controls(self) -> dict: ...

    # -- optional hooks (defaults in Problem) --
    @property
    def thickness(self) -> float: ...

    def force_measure(self) -> tuple[str, int] | None: ...

    def displacement_measure(self, lam: float) -> float: ...

    def reference(self) -> dict: ...

    def default_sif_radius(self) -> float | None: ...

    propagation_force: Callable[[np.ndarray], np.ndarray] | None


@runtime_checkable
class StaticProblem(NamedProblem, Protocol):
    """A problem for ``static``: one continuum solve."""

    def material(self) -> Material: ...

    def boundary_conditions(self) -> list: ...

    # -- optional hooks (defaults in Problem) --
    def continuum_mesh(self) -> tuple[Any, dict[str, int]] | None: ...

    def static_summary(self, result: Any) -> dict: ...


@runtime_checkable
class ContactProblem(NamedProblem, Protocol):
    """A problem for ``contact``: bodies, rigid surfaces, pairs and a schedule."""

    def contact_setup(self) -> ContactSetup: ...

    # -- optional hooks (defaults in Problem) --
    def contact_summary(self, result: Any) -> dict: ...


@runtime_checkable
class ContactGrowthProblem(NamedProblem, Protocol):
    """A problem for ``contact-growth``: cohesive cracks of one body grown by insertion, in contact."""

    def growing_cracks(self) -> list[CohesiveCrack]: ...

    def contact_setup(self, cracks: list[CohesiveCrack]) -> ContactSetup: ...

    # -- optional hooks (defaults in Problem) --
    growing_body: str | None

    def domain(self) -> Domain: ...

    def contact_force(self, model: ContactModel) -> float: ...

    def contact_displacement(self, t: float) -> float: ...

    def contact_columns(self, model: ContactModel, x: np.ndarray, t: float) -> dict: ...

    def broken_length(self, body: Any) -> float: ...

    def contact_summary(self, result: Any) -> dict: ...


#: The optional hooks of each protocol: the :class:`~crackkit.problems.base.Problem` base class provides them.
OPTIONAL_HOOKS: dict[type, frozenset[str]] = {
    NamedProblem: frozenset(),
    LefmProblem: frozenset({"cracks", "size", "load_measure", "reference_K", "reference_validity"}),
    CohesiveProblem: frozenset({"thickness", "force_measure", "displacement_measure", "reference",
                                "default_sif_radius", "propagation_force"}),
    StaticProblem: frozenset({"continuum_mesh", "static_summary"}),
    ContactProblem: frozenset({"contact_summary"}),
    ContactGrowthProblem: frozenset({"growing_body", "domain", "contact_force", "contact_displacement",
                                     "contact_columns", "broken_length", "contact_summary"}),
}


def members(protocol: type) -> list[str]:
    """The members of ``protocol`` (its bases' first), in the order they are declared.

    Parameters
    ----------
    protocol : type
        One of the protocols of this module (or a protocol derived from them).
    """
    names: list[str] = []
    for cls in reversed(protocol.__mro__):
        if cls is object or not getattr(cls, "_is_protocol", False) or cls is Protocol:
            continue
        for name in [*getattr(cls, "__annotations__", {}), *vars(cls)]:
            if not name.startswith("_") and name not in names:
                names.append(name)
    return names


def _defines(obj: Any, name: str) -> bool:
    """Whether ``obj`` has ``name`` as an attribute, without evaluating it (a property stays unread)."""
    try:
        inspect.getattr_static(obj, name)
    except AttributeError:
        return False
    return True


def missing(problem: Any, protocol: type) -> tuple[list[str], list[str]]:
    """The required members and the optional hooks of ``protocol`` that ``problem`` does not define.

    Nothing of ``problem`` is called or evaluated.

    Returns
    -------
    (list of str, list of str)
        Required, optional; methods written ``name()``.
    """
    optional = OPTIONAL_HOOKS.get(protocol, frozenset())
    lack = [n for n in members(protocol) if not _defines(problem, n)]
    shown = [f"{n}()" if callable(getattr(protocol, n, None)) else n for n in lack]
    return ([s for n, s in zip(lack, shown) if n not in optional],
            [s for n, s in zip(lack, shown) if n in optional])


def _listed(names: list[str]) -> str:
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


def require(problem: Any, protocol: type, analysis: str) -> None:
    """Check that ``problem`` is a ``protocol`` before ``analysis`` uses it.

    Parameters
    ----------
    problem : object
        The problem.
    protocol : type
        The protocol the analysis reads (:class:`LefmProblem`, ...).
    analysis : str
        The analysis's name, for the message.

    Raises
    ------
    ProblemError
        One line naming the problem, the analysis and every missing method; when
        only optional hooks are missing (an object that is not a ``Problem``),
        it says that subclassing ``crackkit.api.Problem`` provides them.
    """
    required, optional = missing(problem, protocol)
    if not (required or optional):
        return
    name = getattr(problem, "name", None) or type(problem).__name__
    where = f"crackkit.protocols.{protocol.__name__}"
    if required:
        raise ProblemError(f"problem {name!r} cannot run the analysis {analysis!r}: define "
                           f"{_listed(required)} (see {where})")
    raise ProblemError(f"problem {name!r} cannot run the analysis {analysis!r}: define {_listed(optional)}, "
                       f"or subclass crackkit.api.Problem, which provides them (see {where})")
