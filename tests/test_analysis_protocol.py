"""The analysis protocol (issue 11, items 3 and 5): one ``Stop``, one ``RunResult`` base, analyses as a hook
kind, ``api.run`` only dispatching, and the one run writer.

The third-party analysis is the worked example of ``docs/architecture.md``, executed from the document
itself, so the example cannot go stale.
"""
from __future__ import annotations

import csv
import json
import re
import sys
import types
from pathlib import Path

import pytest

import crackkit.plugin.manager as manager
from crackkit.analyses.base import Analysis, RunResult, Stop, analysis_for, get_analysis
from crackkit.app.api import run
from crackkit.errors import UnknownNameError
from crackkit.io.run_writer import RunWriter

DOC = Path(__file__).resolve().parents[1] / "docs" / "architecture.md"


def _example_module(monkeypatch) -> types.ModuleType:
    """The code block after ``<!-- example: new analysis -->`` in docs/architecture.md, as a module."""
    text = DOC.read_text()
    m = re.search(r"<!-- example: new analysis -->\s*```python\n(.*?)```", text, re.S)
    assert m, "the worked example of a new analysis is missing from docs/architecture.md"
    mod = types.ModuleType("bar_analysis_example")
    monkeypatch.setitem(sys.modules, mod.__name__, mod)  # dataclasses look their module up
    exec(compile(m.group(1), str(DOC), "exec"), mod.__dict__)
    return mod


class Bar:
    """A problem that names the example's analysis."""

    name = "bar-demo"
    analysis = "bar"

    def __init__(self, E: float = 2.0, A: float = 1.0, L: float = 4.0, u_max: float = 1.0, F_max: float = 10.0):
        self.E, self.A, self.L, self.u_max, self.F_max = E, A, L, u_max, F_max
        self.params = {"E": E, "A": A, "L": L, "u_max": u_max, "F_max": F_max}


@pytest.fixture
def with_bar(monkeypatch):
    """This process's components with the example registered as a third-party plug-in (through the hook)."""
    mod = _example_module(monkeypatch)
    comps = manager.collect(manager.make_plugin_manager(autoload=False, extra=[mod]))
    monkeypatch.setattr(manager, "_cache", comps)
    return mod


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_a_third_party_analysis_runs_through_api_run_and_writes_its_files(with_bar, tmp_path):
    assert "bar" in manager.components().analyses.names()
    assert manager.components().analyses.source("bar") != "crackkit.builtin"
    out = tmp_path / "run"
    res = run(Bar(), steps=4, out=out)
    assert isinstance(res, RunResult) and isinstance(res, with_bar.BarResult)
    assert res.stop_reason == "final displacement reached" and res.stiffness == pytest.approx(0.5)
    rows = _rows(out / "history.csv")
    assert list(rows[0]) == ["step", "displacement", "force"] and len(rows) == 5
    assert float(rows[-1]["force"]) == pytest.approx(0.5)
    s = json.loads((out / "summary.json").read_text())
    assert s["analysis"] == "bar" and s["problem"] == "bar-demo" and s["steps"] == 5
    assert s["last_step"] == 4 and s["out"] == str(out) and "plot_error" not in s
    assert (out / "force_displacement.png").exists()


def test_stop_ends_the_run_normally_and_the_summary_says_why(with_bar, tmp_path):
    res = run(Bar(F_max=0.3), steps=4, out=tmp_path / "o", plots=False)
    assert res.stop_reason == "force limit reached (0.3)"
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["stop_reason"] == res.stop_reason and s["last_step"] == 3   # force 0.375 at step 3


def test_an_error_inside_the_loop_leaves_the_files_and_is_raised(with_bar, tmp_path):
    class Broken(Bar):
        @property
        def u_max(self):
            raise RuntimeError("no displacement today")

        @u_max.setter
        def u_max(self, value):
            pass

    with pytest.raises(RuntimeError, match="no displacement"):
        run(Broken(), out=tmp_path / "o")
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["stop_reason"] == "failed at step 0: RuntimeError: no displacement today"


def test_unknown_analysis_lists_the_registered_ones():
    prob = Bar()
    prob.analysis = "no-such-analysis"
    with pytest.raises(UnknownNameError) as err:
        run(prob)
    msg = str(err.value)
    assert "no-such-analysis" in msg
    assert all(n in msg for n in ("lefm-growth", "cohesive", "static", "contact", "contact-growth"))


def test_builtin_analyses_are_registered_through_the_hook():
    comps = manager.collect(manager.make_plugin_manager(autoload=False))
    assert set(comps.analyses.names()) == {"lefm-growth", "cohesive", "static", "contact", "contact-growth"}
    for name in comps.analyses.names():
        assert comps.analyses.source(name).startswith("crackkit.builtin")
        assert issubclass(comps.analyses.get(name), Analysis)
    assert analysis_for("cohesive").name == "cohesive"
    assert callable(get_analysis("static"))


def test_plugins_lists_the_analyses(capsys):
    from crackkit.app.cli import main

    assert main(["plugins", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert {"lefm-growth", "cohesive", "static", "contact", "contact-growth"} <= \
        {e["name"] for e in data["analyses"]}


def test_one_stop_and_one_result_base_for_every_builtin():
    from crackkit.analyses import cohesive_growth, contact, contact_growth, lefm_growth, static

    for mod, cls in ((lefm_growth, "GrowthResult"), (cohesive_growth, "CohesiveResult"),
                     (static, "StaticResult"), (contact, "ContactRunResult"),
                     (contact_growth, "ContactGrowthResult")):
        assert issubclass(getattr(mod, cls), RunResult)
        assert not hasattr(mod, "_Stop") and not hasattr(mod, "_Writer")
        assert getattr(mod, "Stop", Stop) is Stop


def test_the_writer_streams_rows_and_never_loses_the_run_for_a_plot(tmp_path):
    w = RunWriter.open(tmp_path, plots=True, columns=("step", "x"))
    w.row({"step": 0, "x": 0.1, "ignored": 1})
    w.row({"step": 1})
    assert _rows(tmp_path / "history.csv") == [{"step": "0", "x": "0.1"}, {"step": "1", "x": ""}]

    def broken(folder):
        raise ValueError("no backend")

    w.plot("broken", broken)
    w.plot("fine", lambda folder: (folder / "fine.txt").write_text("ok"))
    s = w.finish({"problem": "p", "stop_reason": "done"})
    assert s["plot_error"] == "no backend" and s["last_step"] == 1
    assert json.loads((tmp_path / "summary.json").read_text())["plot_error"] == "no backend"
    assert (tmp_path / "fine.txt").read_text() == "ok"


def test_the_writer_writes_a_vtu_series_and_nothing_without_out(tmp_path):
    import numpy as np

    w = RunWriter.open(tmp_path)
    pts = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    for step in (0, 1):
        w.field_step(step, pts, [("triangle", np.array([[0, 1, 2]]))], point_data={"u": pts * step}, time=0.5 * step)
    series = json.loads((tmp_path / "fields.vtu.series").read_text())
    assert series["files"] == [{"name": "fields/step_0000.vtu", "time": 0.0},
                               {"name": "fields/step_0001.vtu", "time": 0.5}]
    assert (tmp_path / "fields" / "step_0001.vtu").exists()
    none = RunWriter.open(None)
    none.row({"step": 0})
    none.field_step(0, pts, [("triangle", np.array([[0, 1, 2]]))])
    assert none.fields is False and none.finish({"a": 1}) == {"a": 1}
