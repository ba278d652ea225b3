"""Problems declare what they are through the typed protocols of ``crackkit.protocols`` (issue 11, items 3 and 9).

Every built-in problem is the protocol of its analysis; a user's problem that
lacks a required method fails with one line naming it (the command line: exit
2; Python: a ``ProblemError``); a problem written like the built-ins (with
``base_domain``/``base_cracks``) works as a plain ``Problem`` subclass; the
options classes share one validating base (bad values, misspelt keys with
"did you mean").
"""
from __future__ import annotations

import pytest

import crackkit
import crackkit.plugin.manager as plugins
from crackkit import protocols
from crackkit.analyses.base import Options, analysis_for
from crackkit.analyses.cohesive_growth import CohesiveOptions
from crackkit.analyses.contact import ContactOptions
from crackkit.analyses.contact_growth import ContactGrowthOptions
from crackkit.analyses.lefm_growth import GrowthOptions
from crackkit.app.api import run
from crackkit.app.cli import main
from crackkit.errors import CrackkitError, OptionError, ParameterError, ProblemError
from crackkit.geometry import CrackPath, Domain
from crackkit.problems import BUILTIN_PROBLEMS, Displacement, Problem, Traction
from crackkit.problems.wedge_growth import WedgeGrowth
from crackkit.problems.wedge_splitting import WedgeSplitting

PROTOCOL_OF = {"lefm-growth": protocols.LefmProblem, "cohesive": protocols.CohesiveProblem,
               "static": protocols.StaticProblem, "contact": protocols.ContactProblem,
               "contact-growth": protocols.ContactGrowthProblem}


@pytest.mark.parametrize("cls", [*BUILTIN_PROBLEMS, WedgeSplitting, WedgeGrowth], ids=lambda c: c.name)
def test_every_builtin_problem_is_the_protocol_of_its_analysis(cls):
    problem = cls()
    protocol = PROTOCOL_OF[cls.analysis]
    assert analysis_for(cls.analysis).problem_type is protocol
    assert protocols.missing(problem, protocol) == ([], [])   # structural: nothing called
    assert isinstance(problem, protocol)                      # runtime_checkable
    protocols.require(problem, protocol, cls.analysis)


def test_the_optional_hooks_have_their_defaults_in_the_problem_base():
    for protocol, hooks in protocols.OPTIONAL_HOOKS.items():
        assert hooks <= set(protocols.members(protocol)), protocol
        assert all(hasattr(Problem, h) for h in hooks), protocol


# --- a user's problems ------------------------------------------------------------------
class UserBeam(Problem):
    """Written like the built-in problems (``base_domain``, ``base_cracks``), without the mirror mixin."""

    name = "user-beam"
    parameters = {**Problem.elastic_parameters(), **Problem.mesh_parameters(0.25, 0.05)}

    def base_domain(self) -> Domain:
        return Domain.rectangle(0.0, 0.0, 1.0, 2.0)

    def base_cracks(self) -> list[CrackPath]:
        return [CrackPath.straight((0.0, 1.0), (0.3, 1.0))]

    def boundary_conditions(self) -> list:
        return [Displacement("bottom", 0.0, 0.0), Traction("top", (0.0, 1.0))]


class NoBody(Problem):
    """Forgets the body."""

    name = "no-body"
    parameters = {**Problem.elastic_parameters(), **Problem.mesh_parameters(0.25, 0.05)}

    def boundary_conditions(self) -> list:
        return []


class HalfCohesive(Problem):
    """Asks for the cohesive analysis but defines no cohesive law."""

    name = "half-cohesive"
    analysis = "cohesive"
    parameters = {**Problem.elastic_parameters(), **Problem.mesh_parameters(0.25, 0.05)}

    def domain(self) -> Domain:
        return Domain.rectangle(0.0, 0.0, 1.0, 1.0)

    def cohesive_cracks(self) -> list:
        return []


class _UserProblems:
    @staticmethod
    @crackkit.hookimpl
    def crackkit_register_problems(registry) -> None:
        for cls in (UserBeam, NoBody, HalfCohesive):
            registry.add(cls)


@pytest.fixture
def user_problems(monkeypatch):
    comps = plugins.collect(plugins.make_plugin_manager(autoload=False, extra=[_UserProblems]))
    monkeypatch.setattr(plugins, "_cache", comps)
    return comps


def test_a_problem_written_like_the_builtins_keeps_working():
    p = UserBeam()
    assert p.domain().bbox == (0.0, 0.0, 1.0, 2.0)
    assert len(p.cracks()) == 1 and p.size > 0
    assert p.load_measure(None) is None and p.reference_K() is None   # defaults, not probes
    res = run(p, steps=0, fields=False, plots=False)                    # one LEFM solve
    assert res.history and res.history[0]["K_I"] > 0 and "force" not in res.history[0]


def test_a_missing_body_names_what_to_define():
    with pytest.raises(ProblemError) as err:
        NoBody().domain()
    msg = str(err.value)
    assert "\n" not in msg and "'no-body'" in msg and "domain()" in msg and "base_domain()" in msg
    assert isinstance(err.value, NotImplementedError) and isinstance(err.value, CrackkitError)


def test_a_missing_required_method_is_one_line_through_the_api(tmp_path):
    with pytest.raises(ProblemError) as err:
        run(HalfCohesive(), out=tmp_path / "run")
    msg = str(err.value)
    assert "\n" not in msg and "cohesive_law()" in msg and "'cohesive'" in msg and "CohesiveProblem" in msg
    assert not (tmp_path / "run").exists()   # checked before the output folder is touched


@pytest.mark.parametrize("name, needle", [("half-cohesive", "cohesive_law()"), ("no-body", "base_domain()")])
def test_a_missing_required_method_is_one_line_on_the_command_line(user_problems, tmp_path, capsys, name,
                                                                    needle):
    assert main(["run", name, "--out", str(tmp_path / name), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("crackkit: error:") and needle in err


def test_an_object_that_is_not_a_problem_is_told_what_to_define():
    class Bare:
        name, params = "bare", {}

        def contact_setup(self):
            raise AssertionError("not called")

    with pytest.raises(ProblemError, match="contact_summary.*subclass crackkit.api.Problem"):
        protocols.require(Bare(), protocols.ContactProblem, "contact")
    with pytest.raises(ProblemError, match=r"growing_cracks\(\)"):
        protocols.require(Bare(), protocols.ContactGrowthProblem, "contact-growth")


# --- the options base -------------------------------------------------------------------
@pytest.mark.parametrize("cls", [GrowthOptions, CohesiveOptions, ContactOptions, ContactGrowthOptions])
def test_every_options_class_has_the_one_base(cls):
    assert issubclass(cls, Options)


@pytest.mark.parametrize("cls, bad", [(GrowthOptions, {"steps": -1}), (GrowthOptions, {"sif_method": "j"}),
                                      (CohesiveOptions, {"rtol": 0}), (CohesiveOptions, {"line_search": "x"}),
                                      (ContactOptions, {"steps": 0}), (ContactGrowthOptions, {"backoff": "maybe"}),
                                      (ContactGrowthOptions, {"radii": (0.1, 0.0)})])
def test_an_options_class_rejects_a_bad_value(cls, bad):
    key = next(iter(bad))
    with pytest.raises(ParameterError) as err:
        cls.from_options(bad)
    assert err.value.key == key


@pytest.mark.parametrize("cls, key, close", [(GrowthOptions, "corector", "corrector"),
                                             (CohesiveOptions, "line_serch", "line_search"),
                                             (ContactOptions, "stpes", "steps"),
                                             (ContactGrowthOptions, "insertion", "insertions")])
def test_a_misspelt_option_says_did_you_mean(cls, key, close):
    with pytest.raises(OptionError, match=f"did you mean '{close}'") as err:
        cls.from_options({key: 1})
    assert isinstance(err.value, TypeError) and err.value.key == key


def test_the_criteria_are_checked_once_and_the_driver_comes_first():
    assert GrowthOptions.from_options({"criteria": ("msed", "mts")}).criteria == ("mts", "msed")
    assert CohesiveOptions.from_options({"criterion": "mts", "criteria": "msed,mts"}).criteria == ("mts", "msed")
    with pytest.raises(CrackkitError, match="nonsense"):
        ContactGrowthOptions.from_options({"criteria": ("nonsense",)})


def test_the_run_options_of_other_analyses_are_ignored():
    opts = CohesiveOptions.from_options({"corrector": True, "max_length": 2.0, "steps": 3})
    assert opts.steps == 3
    assert ContactOptions.from_options({"criterion": "mts", "plots": False}).steps is None
    with pytest.raises(OptionError):
        GrowthOptions.from_options({"plots_every": 2})
