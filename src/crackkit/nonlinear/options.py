"""Settings and results of the one Newton: :class:`NewtonOptions`, :class:`StepResult`, :class:`RunResult`."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import ParameterError, SolverError
from ..validate import choice, integer, number

__all__ = ["NewtonOptions", "StepResult", "RunResult", "NonlinearSolverError", "FAILURE_REASONS",
           "LINE_SEARCHES", "ROUNDOFF", "TOLERANCES", "THAW_RULES"]

#: Why an increment or a run can fail.
FAILURE_REASONS = ("max-iterations", "divergence", "singular-matrix", "line-search", "non-finite",
                   "min-increment")

#: The residual counts as converged below this fraction of the increment's initial residual
#: whatever the force scale (round-off floor, e.g. when all reactions vanish).
ROUNDOFF = 1e-12

#: Accepted line searches.
LINE_SEARCHES = ("energy", "residual", "backtrack", "none")

#: Accepted combinations of the relative and the absolute residual tolerance.
TOLERANCES = ("sum", "max")

#: Accepted treatments of a released (thawed) set that fails the test (see ``NewtonOptions.thaw_rule``).
THAW_RULES = ("accept", "iterate")


class NonlinearSolverError(SolverError):
    """A nonlinear solve failed; ``reason`` is one of :data:`FAILURE_REASONS`.

    Attributes
    ----------
    reason : str
    last : StepResult or None
        The last failed attempt (its ``reason`` tells why that one failed).
    """

    def __init__(self, reason: str, message: str, last: "StepResult | None" = None) -> None:
        self.reason = reason
        self.last = last
        super().__init__(message)


@dataclass
class NewtonOptions:
    """Settings of :class:`NewtonSolver` (validated on construction).

    Parameters
    ----------
    max_iter : int
        Newton iterations per increment.
    rtol : float
        Residual tolerance relative to the force scale.
    etol : float
        Energy-norm tolerance relative to the first iteration.
    atol : float
        Absolute residual floor (force units).
    force_scale : float
        Lower bound of the force scale (useful at the start of loading).
    line_search : {"energy", "residual", "backtrack", "none"}
        ``"energy"``: find a zero of ``s(eta) = du . r(u + eta du)`` (Crisfield),
        accepted once ``|s(eta)| <= ls_tol |s(0)|``; ``"residual"``:
        backtracking on ``||r_f||^2`` with an Armijo condition and quadratic
        interpolation; ``"backtrack"``: the full step is taken and evaluated
        with its tangent, and while its residual norm is larger than that of
        the iterate it came from the correction is halved (``u_prev + du / 2^k``,
        each trial evaluated with its tangent, the last one kept), at most
        ``ls_max`` times (a count shared with ``halve_on_error``): no extra
        residual evaluation when the full step is good (contact, where
        active-set flips make a step grow the residual now and then).
    ls_max : int
        Residual evaluations per line search (``"backtrack"``: halvings).
    ls_tol : float
        Energy line search: acceptance ratio ``|s(eta)| / |s(0)|``.
    ls_min : float
        Smallest step length the line search may take.
    ls_max_step : float
        Largest step length (energy line search extrapolation).
    divergence : float, optional
        The increment diverges when the residual exceeds this factor times
        the larger of its initial value and the force scale (None: never).
    backend : str
        Linear solver back-end (see :func:`crackkit.linalg.factorize`).
    check_singular : bool
        Probe factorisations for singularity (with ``reuse_analysis``: the
        first one of each sparsity pattern, and refactorisations whose
        pivots PARDISO perturbed; see
        :meth:`crackkit.linalg.Factorization.refactor`).
    reuse_analysis : bool
        Keep one factorisation across iterations and increments and
        refactorise it, reusing the sparse solver's ordering and symbolic
        analysis while the tangent's sparsity pattern is unchanged. False:
        a fresh :func:`~crackkit.linalg.factorize` every iteration.
    initial_increment, min_increment, max_increment : float
        Load-parameter increments of :meth:`NewtonSolver.run`.
    cutback : float
        Factor applied to the increment after a failure (0 < cutback < 1).
    grow : float
        Factor applied after ``easy_iterations``-or-fewer iterations (>= 1).
    easy_iterations : int
        Iteration count below which an increment counts as easy.
    predictor : {"none", "secant"}
        Start of an increment: the last converged state with the new
        prescribed values (``"none"``), or extrapolated along the previous
        converged increment (``"secant"``).
    jumps : tuple of float
        Jumps tried by :meth:`NewtonSolver.run` when the increment has been cut
        below ``min_increment``, in multiples of ``initial_increment`` (e.g.
        ``(1, 2, 4)``); default none. See :meth:`NewtonSolver.run`.
    jump_iterations : int
        Newton iterations (without line search) allowed for a jump.
    fallback_line_search : {"energy", "residual", "none"}, optional
        :meth:`NewtonSolver.run` retries a failed increment once with this line
        search before cutting it back (plain Newton and line-search Newton fail
        on different increments of softening problems).
    cycle_iterations : int, optional
        Once the iterations cycle, give the fallback this many more iterations
        before giving up on the increment (reason ``max-iterations``, the
        message says it cycled); default: up to ``max_iter``.
    energy_test : bool
        Require the energy-norm test besides the residual test (default True;
        False: the residual test alone, as for a continuum body whose force
        scale already includes the round-off floor).
    freeze_after : int, optional
        Event control, for models with the ``freeze_events`` hook (see
        :mod:`crackkit.nonlinear.protocol`): from this iteration on, while the
        last evaluations still switched (``events`` > 0, or always without
        that hook), the model keeps its current active set and stick/slip
        state, so that a point chattering at a switch cannot hold the
        convergence test hostage. Once the frozen system converges the set is
        released and checked (hysteresis: the model's band decides what
        switches); if the released residual fails the test the iterations go
        on, at most ``max_thaws`` times, after which the frozen equilibrium is
        accepted (``StepResult.frozen``). Default None: never frozen.
    max_thaws : int
        Releases of a frozen set per increment (see ``freeze_after``).
    easy_streak : int
        Easy increments in a row (``easy_iterations`` or fewer iterations)
        before the increment grows by ``grow`` (default 1: after each).
    end_snap : float, optional
        A target closer than this to the end of the run is replaced by the end
        (default ``0.25 * min_increment``).
    end_tolerance : float, optional
        The run has reached its end once closer to it than this (default
        ``1e-12`` of the larger of the span of the run and 1).
    tolerance : {"sum", "max"}
        How the residual test combines its parts: ``"sum"`` (default),
        ``|r| <= rtol F + atol + roundoff |r_0|``; ``"max"``,
        ``|r| <= max(rtol F, atol)`` (``atol`` then a round-off floor of its
        own, e.g. ``1e-12`` of the model's force scale for a step that loads
        nothing).
    roundoff : float
        The ``"sum"`` test passes below this fraction of the increment's
        initial residual (default :data:`ROUNDOFF`).
    atol_secondary : float, optional
        ``atol`` of the secondary DOFs (``secondary_dofs``: pressures); default ``atol``.
    reaction_scale : bool
        The force scale includes the norm of the reactions at the prescribed
        DOFs (default True; False: the dead load, ``force_scale`` and the
        model's ``reference_forces`` only).
    cycle_window : int
        Iterations of the cycling test: the iterations cycle when the best
        residual of the last ``cycle_window`` has not halved the best before
        them (at least ``2 cycle_window`` residuals). Default 2.
    cycle_steps : tuple of float, optional
        Cycling fallback by step lengths instead of the secant tangent or the
        residual line search: on every iteration at which the iterations cycle
        (tested afresh each time), the first of these step lengths (e.g.
        ``(1, 0.5, 0.25, 0.125)``) whose residual norm is below the present
        one is taken, else the one with the smallest residual; the step taken
        is not backtracked. Default None (the sticky fallback: secant tangent
        or residual line search for the rest of the increment).
    halve_on_error : int
        An evaluation after an update that raises
        (:class:`~crackkit.errors.SolverError`, ``FloatingPointError``: an
        inverted element) halves the update back towards the last admissible
        iterate (``u_prev + du / 2^k``), at most this many times per update
        (a count shared with the ``"backtrack"`` halvings). Default 0: the
        increment fails.
    thaw_rule : {"accept", "iterate"}
        Event control (``freeze_after``). ``"accept"`` (default): the set may
        be frozen while at most ``max_thaws`` releases were made; a released
        state that fails the test is iterated on while releases remain, after
        that the frozen equilibrium is accepted. ``"iterate"``: at most
        ``max_thaws`` freezes; a frozen state that converges is released and
        evaluated again as any iterate (the iteration goes on from it if it
        fails), the frozen equilibrium is never accepted as such.
    event_rtol : float, optional
        Acceptance of a state stalled on events: after ``event_after``
        iterations (since the last ``augment``), a state at which the
        iterations cycle (see ``cycle_window``), or the last of the budget
        while the model's events still switched over the last three
        evaluations (a residual still falling, slowly, through switches), and
        whose primary residual is below ``event_rtol`` times the force scale
        passes the primary test (``StepResult.event_accepted``). Default
        None: off.
    event_after : int
        See ``event_rtol``.
    max_augment : int
        Models with the ``needs_augmentation`` / ``augment`` hooks (augmented
        Lagrangian, see :mod:`crackkit.nonlinear.protocol`): at most this many
        multiplier updates per increment. Once an iterate is nearly in
        equilibrium (primary residual below ``augment_rtol`` of the force
        scale, or converged) and the model asks for it, ``augment()`` is
        called, the same state is evaluated again and the iteration goes on
        with a fresh budget of ``max_iter`` iterations (the iterations since
        the update: the cycling and event tests count from it too).
    augment_rtol : float
        See ``max_augment``.
    """

    max_iter: int = 25
    rtol: float = 1e-8
    etol: float = 1e-16
    atol: float = 0.0
    force_scale: float = 0.0
    line_search: str = "energy"
    ls_max: int = 8
    ls_tol: float = 0.5
    ls_min: float = 1e-3
    ls_max_step: float = 2.0
    divergence: float | None = 1e8
    backend: str = "auto"
    check_singular: bool = True
    reuse_analysis: bool = True
    initial_increment: float = 0.05
    min_increment: float = 1e-6
    max_increment: float = 0.1
    cutback: float = 0.5
    grow: float = 1.5
    easy_iterations: int = 5
    predictor: str = "none"
    jumps: tuple = ()
    jump_iterations: int = 50
    cycle_iterations: int | None = None
    fallback_line_search: str | None = None
    energy_test: bool = True
    freeze_after: int | None = None
    max_thaws: int = 2
    easy_streak: int = 1
    end_snap: float | None = None
    end_tolerance: float | None = None
    tolerance: str = "sum"
    roundoff: float = ROUNDOFF
    atol_secondary: float | None = None
    reaction_scale: bool = True
    cycle_window: int = 2
    cycle_steps: tuple | None = None
    halve_on_error: int = 0
    thaw_rule: str = "accept"
    event_rtol: float | None = None
    event_after: int = 8
    max_augment: int = 12
    augment_rtol: float = 1e-5

    def __post_init__(self) -> None:
        self.max_iter = integer("max_iter", self.max_iter, ge=1)
        self.rtol = number("rtol", self.rtol, gt=0.0)
        self.etol = number("etol", self.etol, gt=0.0)
        self.atol = number("atol", self.atol, ge=0.0)
        self.force_scale = number("force_scale", self.force_scale, ge=0.0)
        self.line_search = choice("line_search", self.line_search, LINE_SEARCHES)
        self.ls_max = integer("ls_max", self.ls_max, ge=1)
        self.ls_tol = number("ls_tol", self.ls_tol, gt=0.0, lt=1.0)
        self.ls_min = number("ls_min", self.ls_min, gt=0.0, lt=1.0)
        self.ls_max_step = number("ls_max_step", self.ls_max_step, ge=1.0)
        if self.divergence is not None:
            self.divergence = number("divergence", self.divergence, gt=1.0)
        self.reuse_analysis = bool(self.reuse_analysis)
        self.initial_increment = number("initial_increment", self.initial_increment, gt=0.0)
        self.min_increment = number("min_increment", self.min_increment, gt=0.0)
        self.max_increment = number("max_increment", self.max_increment, gt=0.0)
        if self.min_increment > self.max_increment:
            raise ParameterError("min_increment", self.min_increment,
                                 f"a value <= max_increment = {self.max_increment:g}")
        self.cutback = number("cutback", self.cutback, gt=0.0, lt=1.0)
        self.grow = number("grow", self.grow, ge=1.0)
        self.easy_iterations = integer("easy_iterations", self.easy_iterations, ge=0)
        self.predictor = choice("predictor", self.predictor, ("none", "secant"))
        self.jumps = tuple(number("jumps", j, gt=0.0) for j in self.jumps)
        self.jump_iterations = integer("jump_iterations", self.jump_iterations, ge=1)
        if self.cycle_iterations is not None:
            self.cycle_iterations = integer("cycle_iterations", self.cycle_iterations, ge=1)
        if self.fallback_line_search is not None:
            self.fallback_line_search = choice("fallback_line_search", self.fallback_line_search, LINE_SEARCHES)
        self.energy_test = bool(self.energy_test)
        if self.freeze_after is not None:
            self.freeze_after = integer("freeze_after", self.freeze_after, ge=1)
        self.max_thaws = integer("max_thaws", self.max_thaws, ge=0)
        self.easy_streak = integer("easy_streak", self.easy_streak, ge=1)
        if self.end_snap is not None:
            self.end_snap = number("end_snap", self.end_snap, ge=0.0)
        if self.end_tolerance is not None:
            self.end_tolerance = number("end_tolerance", self.end_tolerance, ge=0.0)
        self.tolerance = choice("tolerance", self.tolerance, TOLERANCES)
        self.roundoff = number("roundoff", self.roundoff, ge=0.0)
        if self.atol_secondary is not None:
            self.atol_secondary = number("atol_secondary", self.atol_secondary, ge=0.0)
        self.reaction_scale = bool(self.reaction_scale)
        self.cycle_window = integer("cycle_window", self.cycle_window, ge=1)
        if self.cycle_steps is not None:
            self.cycle_steps = tuple(number("cycle_steps", a, gt=0.0) for a in self.cycle_steps)
            if not self.cycle_steps:
                raise ParameterError("cycle_steps", self.cycle_steps, "at least one step length, or None")
        self.halve_on_error = integer("halve_on_error", self.halve_on_error, ge=0)
        self.thaw_rule = choice("thaw_rule", self.thaw_rule, THAW_RULES)
        if self.event_rtol is not None:
            self.event_rtol = number("event_rtol", self.event_rtol, gt=0.0)
        self.event_after = integer("event_after", self.event_after, ge=0)
        self.max_augment = integer("max_augment", self.max_augment, ge=0)
        self.augment_rtol = number("augment_rtol", self.augment_rtol, ge=0.0)

    @property
    def secondary_atol(self) -> float:
        """``atol`` of the secondary DOFs (``atol_secondary``, default ``atol``)."""
        return self.atol if self.atol_secondary is None else self.atol_secondary

    def primary_ok(self, rn1: float, F: float, r0: float) -> bool:
        """The residual test of the primary DOFs: norm ``rn1``, force scale ``F``, initial residual ``r0``."""
        if self.tolerance == "max":
            return rn1 <= max(self.rtol * F, self.atol)
        return rn1 <= self.rtol * F + self.atol + self.roundoff * r0

    def secondary_ok(self, rn2: float, F2: float) -> bool:
        """The residual test of the secondary DOFs (pressures) against their own scale ``F2``."""
        if self.tolerance == "max":
            return rn2 <= max(self.rtol * F2, self.secondary_atol)
        return rn2 <= self.rtol * F2 + self.secondary_atol

    def cycles(self, hist: list) -> bool:
        """Whether the best of the last ``cycle_window`` residuals of ``hist`` has not halved the best before."""
        w = self.cycle_window
        return len(hist) >= 2 * w and min(hist[-w:]) > 0.5 * min(hist[:-w])

    @property
    def snap(self) -> float:
        """The end-of-run snapping distance (``end_snap`` or ``0.25 * min_increment``)."""
        return 0.25 * self.min_increment if self.end_snap is None else self.end_snap


@dataclass
class StepResult:
    """Outcome of one increment.

    Attributes
    ----------
    converged : bool
    u : ndarray
        Final iterate (the converged solution when ``converged``).
    state : dict or Any
        Trial history at ``u`` (commit it only when ``converged``).
    lam0, lam1 : float
        The increment.
    iterations : int
    reason : str
        ``""`` on convergence, else one of :data:`FAILURE_REASONS`.
    message : str
        Human-readable explanation.
    residuals : list of float
        Free-DOF residual norm at each iterate.
    energies : list of float
        Energy norm ``|r_k . K^-1 r_k|`` of the iterates that passed the residual test.
    force_scale : float
        The force scale of the convergence test at the end.
    reactions : ndarray
        Residual at the prescribed DOFs (the reactions), when converged.
    line_search_steps : list of float
        Step length taken at each iteration.
    u0 : ndarray
        The converged solution the increment started from.
    cycling : bool
        The iterations cycled at some point (no halving of the best residual in
        two iterations) and the fallback (secant tangent or residual line
        search) was used from then on.
    jump : bool
        The increment was a jump over a local limit point (see
        :meth:`NewtonSolver.run`).
    events : list of int
        Switches per evaluation (models with the ``events`` hook).
    frozen : bool
        Converged with the model's switches frozen (see ``NewtonOptions.freeze_after``).
    thaws : int
        Releases of a frozen set in the increment.
    event_accepted : bool
        The primary residual test was passed as a state stalled on events
        (``NewtonOptions.event_rtol``), at some iterate of the increment.
    augmentations : int
        Multiplier updates (``augment``) made in the increment.
    cause : str
        On failure, the bare cause: the text of the exception that stopped
        the increment (the model's evaluation, the factorisation), or
        ``"non-finite residual"`` / ``"non-finite update"``; ``""`` otherwise.
    attempts : list of str
        Failures of the attempts of the increment before the last one (e.g.
        ``"energy-max-iterations"`` before the fallback line search), recorded
        by the stepper in :attr:`RunResult.failures` when the increment fails.
    node : bool
        The increment ends on one of the ``nodes`` of
        :meth:`crackkit.nonlinear.LoadStepper.run` (a quadrature node, not a
        step of the schedule).
    """

    converged: bool
    u: np.ndarray
    state: Any
    lam0: float
    lam1: float
    iterations: int = 0
    reason: str = ""
    message: str = ""
    residuals: list = field(default_factory=list)
    energies: list = field(default_factory=list)
    force_scale: float = 0.0
    reactions: np.ndarray | None = None
    line_search_steps: list = field(default_factory=list)
    u0: np.ndarray | None = None
    cycling: bool = False
    jump: bool = False
    events: list = field(default_factory=list)
    frozen: bool = False
    thaws: int = 0
    event_accepted: bool = False
    augmentations: int = 0
    cause: str = ""
    attempts: list = field(default_factory=list)
    node: bool = False


@dataclass
class RunResult:
    """Outcome of :meth:`NewtonSolver.run`.

    Attributes
    ----------
    u, state : the last converged solution and history.
    lam : float
        Last converged load parameter.
    steps : list of StepResult
        Converged increments, in order.
    cutbacks : int
        Failed (or rejected) attempts (not the redos of :class:`~crackkit.nonlinear.stepping.Redo`).
    failures : list of str
        Reason of every failed attempt (``"rejected"``, ``"redo"``: turned down by ``accept``).
    stopped : bool
        The ``stop`` callback ended the run before ``lam_end``.
    jumps : int
        Increments accepted as jumps over local limit points.
    """

    u: np.ndarray
    state: Any
    lam: float
    steps: list = field(default_factory=list)
    cutbacks: int = 0
    failures: list = field(default_factory=list)
    stopped: bool = False
    jumps: int = 0


