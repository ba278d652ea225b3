"""Help texts, ``crackkit show``, "did you mean", generated parameter docs, plots and run summaries."""
from __future__ import annotations

import argparse
import io
import json
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from crackkit.app.cli import HelpFormatter, main, make_parser

DOCS = Path(__file__).resolve().parents[1] / "docs"


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _documented_actions(parser: argparse.ArgumentParser):
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._SubParsersAction)):
            continue
        yield action


# --- help -------------------------------------------------------------------------------
def test_every_option_of_every_subcommand_has_help_and_default():
    parser = make_parser()
    subs = _subparsers(parser)
    assert {"plugins", "show", "kink", "sif", "run", "compare", "sweep"} <= set(subs)
    for cmd, sp in subs.items():
        fmt = HelpFormatter(prog=f"crackkit {cmd}")
        for action in _documented_actions(sp):
            name = "/".join(action.option_strings) or action.dest
            assert action.help and action.help.strip(), f"crackkit {cmd} {name} has no help"
            text = fmt._get_help_string(action)
            optional_positional = not action.option_strings and action.nargs == "?"
            if action.required or (not action.option_strings and not optional_positional):
                continue  # required arguments have no default
            assert "default" in text, f"crackkit {cmd} {name}: help shows no default: {text!r}"
        help_text = sp.format_help()
        assert "``" not in help_text
        for action in _documented_actions(sp):
            if action.option_strings:
                assert action.option_strings[-1] in help_text


def test_top_level_help_is_plain_text():
    text = make_parser().format_help()
    assert "``" not in text
    assert "show" in text and "run" in text
    for action in _documented_actions(make_parser()):
        assert action.help


# --- show ---------------------------------------------------------------------------------
def test_show_sent_lists_every_declared_parameter_with_its_default(capsys):
    from crackkit.app.paramdoc import format_default
    from crackkit.problems.sent import SENT

    assert main(["show", "sent"]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    for key, p in SENT.parameters.items():
        row = next((ln for ln in lines if ln.split()[:1] == [key]), None)
        assert row is not None, f"{key} missing from 'crackkit show sent'"
        assert row.split()[1] == format_default(p.default), row
        assert p.doc in row
    assert re.search(r"^\s*nu\s+0\.3\s+> -1, < 0\.5\s", out, re.M)


def test_show_json_and_markdown_and_kind(capsys):
    assert main(["show", "sent", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["kind"] == "problem" and data["name"] == "sent"
    rows = {r["name"]: r for r in data["parameters"]}
    assert rows["a"]["default"] == 0.3 and rows["a"]["allowed"] == "> 0" and rows["a"]["doc"] == "crack length"
    assert rows["plane"]["allowed"] == "strain, stress"
    assert main(["show", "--kind", "criterion", "mts", "--json"]) == 0
    crit = {r["name"]: r for r in json.loads(capsys.readouterr().out)["parameters"]}
    assert crit["Gc"]["default"] == 1.0 and crit["Gc"]["allowed"] == "> 0"
    assert crit["source"]["allowed"] == "k, fields"
    assert main(["show", "bilinear", "--markdown"]) == 0
    md = capsys.readouterr().out
    assert md.startswith("| key | default | allowed | meaning |") and "`sigma_max`" in md
    assert main(["show", "--kind", "material", "linear-elastic"]) == 0
    assert "-1 < nu < 0.5" in capsys.readouterr().out


def test_show_unknown_name_is_one_line_exit_2_listing_known_names(capsys):
    assert main(["show", "snet"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err
    assert "'sent'" in err and "mts" in err and "bilinear" in err and "linear-elastic" in err
    assert main(["show", "--kind", "law", "sent"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "bilinear" in err


# --- did you mean -------------------------------------------------------------------------
def test_misspelt_set_key_suggests_the_parameter(capsys):
    assert main(["sif", "sent", "--set", "sigam=2"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "did you mean 'sigma'?" in err
    assert main(["sif", "dcb", "--set", "sigmamax=2"]) == 2
    assert "did you mean 'sigma_max'?" in capsys.readouterr().err


def test_misspelt_config_key_suggests_the_key(tmp_path, capsys):
    cfg = tmp_path / "run.toml"
    cfg.write_text('problem = "sent"\nstep = 3\n')
    assert main(["run", "--config", str(cfg), "--out", str(tmp_path / "never")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "did you mean 'steps'?" in err
    assert not (tmp_path / "never").exists()


# --- generated docs -----------------------------------------------------------------------
def test_problems_doc_tables_match_the_declarations():
    from crackkit.app.paramdoc import problem_block, render_problems_doc
    from crackkit.problems import BUILTIN_PROBLEMS

    text = (DOCS / "problems.md").read_text()
    for cls in BUILTIN_PROBLEMS:
        assert problem_block(cls.name) in text, (
            f"docs/problems.md: the parameter table of {cls.name!r} is missing or stale; "
            "run python -m crackkit.paramdoc docs/problems.md")
    assert render_problems_doc(text) == text


def test_parameter_table_rows_follow_the_validating_declaration():
    from crackkit.app.paramdoc import parameter_table
    from crackkit.problems.dcb import DCB

    rows = parameter_table("problem", "dcb")
    assert [r["name"] for r in rows] == list(DCB.parameters)
    byname = {r["name"]: r for r in rows}
    assert byname["steps"]["allowed"] == "integer >= 1" and byname["K0"]["default_text"] == "auto"
    law = {r["name"]: r for r in parameter_table("law", "trapezoidal")}
    assert set(law) >= {"Gc", "sigma_max", "lambda_1", "lambda_2"}


# --- plots ----------------------------------------------------------------------------------
@pytest.fixture
def saved_figures(monkeypatch):
    """Every matplotlib figure saved while the test runs, by file name."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    saved: dict[str, Figure] = {}
    original = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        saved[Path(str(fname)).name] = self
        return original(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    return saved


def _assert_path_axes(fig):
    ax = fig.axes[0]
    assert ax.get_xlabel() == "x" and ax.get_ylabel() == "y"
    assert ax.get_aspect() == 1.0


def test_path_plot_has_labelled_axes_and_equal_aspect(tmp_path):
    from crackkit.geometry import CrackPath
    from crackkit.io.writer import path_title, plot_path

    fig = plot_path(tmp_path / "path.png", None, [CrackPath.straight((0.0, 0.0), (1.0, 0.1))], "t")
    _assert_path_axes(fig)
    assert (tmp_path / "path.png").exists()
    assert path_title("dcb", "cohesive path", None) == "dcb: cohesive path"
    assert path_title("sent", "crack path", "mts") == "sent: crack path (mts)"


def test_compare_and_sweep_overlays_have_labelled_axes_and_equal_aspect(tmp_path, saved_figures):
    from crackkit.io.compare import write_comparison
    from crackkit.app.sweep import SweepJob, SweepResult, _plots

    paths = [[[0.0, 0.0], [0.5, 0.1], [1.0, 0.3]]]
    summary = {"steps": 2, "states": 3, "stop_reason": "done", "final_length": [1.0], "wall_time": 0.1}
    results = [{"criterion": c, "summary": summary, "history": [{"step": 0, "theta_deg": 0.0}], "paths": paths}
               for c in ("mts", "msed")]
    write_comparison(tmp_path, "p", results)
    _assert_path_axes(saved_figures["compare_paths.png"])
    res = SweepResult("p", [SweepJob(0, {"a": 1}, "mts")], [{"status": "done", "paths": paths}])
    _plots(tmp_path, res)
    _assert_path_axes(saved_figures["sweep_paths.png"])


def test_sif_angles_curves_of_every_tip_stay_visible(tmp_path, saved_figures):
    from crackkit.geometry import CrackPath
    from crackkit.io.writer import plot_run

    # a symmetric crack: both tips have the same K and angles, the curves coincide
    hist = [{"step": s, "tip": t, "crack_length": 0.2 + 0.01 * s, "K_I": 1.0 + s, "K_II": 0.1,
             "theta_mts_deg": -5.0 + s} for s in range(3) for t in (0, 1)]
    result = SimpleNamespace(problem="center-crack", history=hist,
                             paths=[CrackPath.straight((-0.1, 0.0), (0.1, 0.0))],
                             options=SimpleNamespace(criterion="mts", criteria=("mts",)))
    plot_run(tmp_path, result)
    fig = saved_figures["sif_angles.png"]
    for ax in fig.axes:
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        tip0 = [ln for k, ln in lines.items() if k.endswith("tip 0")]
        tip1 = [ln for k, ln in lines.items() if k.endswith("tip 1")]
        assert tip0 and len(tip0) == len(tip1)
        for a, b in zip(tip0, tip1):
            assert (a.get_marker(), a.get_linestyle()) != (b.get_marker(), b.get_linestyle())
    _assert_path_axes(saved_figures["path.png"])


# --- runs -----------------------------------------------------------------------------------
def test_lefm_summary_records_the_da_used_and_counts_growth_steps(tmp_path):
    from crackkit.app.api import run

    out = tmp_path / "o"
    res = run("sent", parameters=dict(h=0.25, h_tip=0.03), steps=1, out=out, fields=False, plots=False)
    s = json.loads((out / "summary.json").read_text())
    assert isinstance(s["da"], float) and s["da"] > 0
    assert s["da"] == pytest.approx(min(0.02 * res_size(res), 0.1 * 0.3))
    assert s["steps"] == 1 and s["states"] == 2
    assert res.paths[0].length == pytest.approx(0.3 + s["da"], rel=1e-6)


def res_size(res) -> float:
    from crackkit.app.api import make_problem

    return make_problem("sent", res.parameters).size


def test_steps_message_counts_one_way():
    from crackkit.app.cli_run import steps_text

    assert steps_text({"steps": 10, "states": 11}) == "10 growth steps, 11 states"
    assert steps_text({"steps": 1, "states": 2}) == "1 growth step, 2 states"
    assert steps_text({"steps": 40}) == "40 steps"


def test_progress_bar_writes_plain_lines_when_not_a_terminal():
    from crackkit.app.cli_run import ProgressBar

    log = io.StringIO()
    bar = ProgressBar("sent", stream=log)
    for step in (0, 1, 1, 2):
        bar(step, 2, "a=0.3")
    text = log.getvalue()
    assert "\r" not in text and "#" not in text
    assert text.splitlines() == [ln for ln in text.splitlines() if ln.startswith("sent: step ")]
    assert len(text.splitlines()) == 3

    class Tty(io.StringIO):
        def isatty(self) -> bool:
            return True

    tty = Tty()
    bar = ProgressBar("sent", stream=tty)
    bar(1, 2)
    bar(2, 2)
    assert tty.getvalue().count("\r") == 2 and tty.getvalue().endswith("\n")
    assert np.isfinite(bar.t0)


def test_a_reader_that_goes_away_is_not_an_error(monkeypatch, capsys):
    """``crackkit show NAME | head``: the closed pipe ends the command quietly, exit 0."""
    import io

    from crackkit.app.cli import main

    class ClosedPipe(io.StringIO):
        def write(self, s):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr("sys.stdout", ClosedPipe())
    assert main(["show", "sent"]) == 0
    assert capsys.readouterr().err == ""


def test_a_misspelt_criterion_parameter_is_one_line_with_did_you_mean(tmp_path, capsys):
    from crackkit.app.cli import main

    code = main(["run", "sent", "--criterion", "mts", "--criterion-set", "r_cc=0.01", "--steps", "1",
                 "--no-fields", "--quiet", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1
    assert "r_cc" in err and "did you mean 'r_c'" in err
