"""Bad ``--out`` folders, reused folders (``--overwrite``) and runs that stop part-way (Ctrl-C, errors).

Issue 10, items 5-7: an output folder that cannot be used is one line and exit status 2 before any work;
a non-empty one is refused unless ``--overwrite``, which removes crackkit's files (and only those) first;
a run stopped by Ctrl-C or an error keeps its finished steps and writes ``summary.json`` (why, and the
last complete step) and the plots of what it has, and the command line exits 130 (Ctrl-C), 2 (a crackkit
error) or 1 (another error), with one line on stderr.
"""
from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from crackkit.app.cli import main
from crackkit.app.cli_run import ProgressBar
from crackkit.errors import OutputFolderError, SolverError

#: A coarse SENT: a growth step takes a fraction of a second.
SENT = ["--set", "a=0.3", "--set", "h=0.1", "--set", "h_tip=0.02", "--da", "0.08"]
SENT_PARAMS = {"a": 0.3, "h": 0.1, "h_tip": 0.02}


def _steps(folder: Path) -> list[int]:
    with open(folder / "history.csv") as f:
        return sorted({int(r["step"]) for r in csv.DictReader(f)})


def _summary(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def _one_line(err: str) -> str:
    err = err.strip()
    assert err.count("\n") == 0 and "Traceback" not in err, err
    return err


def _raise_at(step: int, exc: BaseException):
    """A ``ProgressBar.__call__`` that raises ``exc`` when the run reports ``step``."""

    def call(self, s, total, message=""):
        if s >= step:
            raise exc

    return call


@pytest.fixture
def no_meshing(monkeypatch):
    """Any meshing fails the test: the checks must come before the work."""
    import crackkit.fracture.lefm

    def refuse(*a, **k):
        raise AssertionError("meshing started before the output folder was checked")

    monkeypatch.setattr(crackkit.fracture.lefm, "build_mesh", refuse)


# --- item 5: an --out that cannot be used ------------------------------------------------------
@pytest.mark.parametrize("command", [["run", "sent"], ["compare", "sent", "--criteria", "mts,msed"],
                                     ["sweep", "sent", "--vary", "a=0.2,0.3"]])
@pytest.mark.parametrize("bad,why", [("/proc/crackkit-x", "cannot create the folder"),
                                     ("a-file", "exists and is not a folder"),
                                     ("a-file/sub", "cannot create the folder (Not a directory)")])
def test_unusable_out_is_one_line_and_exit_2_before_any_work(command, bad, why, tmp_path, monkeypatch, capsys,
                                                             no_meshing):
    monkeypatch.chdir(tmp_path)
    Path("a-file").write_text("not a folder\n")
    extra = ["--scheduler", "serial"] if command[0] != "run" else []
    code = main([*command, *extra, "--steps", "1", "--quiet", "--out", bad])
    err = _one_line(capsys.readouterr().err)
    assert code == 2
    assert err.startswith(f"crackkit: error: --out '{bad}': {why}"), err
    assert Path("a-file").read_text() == "not a folder\n"
    assert sorted(os.listdir(tmp_path)) == ["a-file"]       # nothing created


def test_api_refuses_unusable_and_non_empty_out(tmp_path, no_meshing):
    from crackkit.app.api import compare, run
    from crackkit.app.sweep import sweep

    (tmp_path / "f").write_text("x")
    with pytest.raises(OutputFolderError, match=r"^out '.*f': exists and is not a folder"):
        run("sent", out=tmp_path / "f")
    full = tmp_path / "full"
    full.mkdir()
    (full / "notes.txt").write_text("mine")
    for call in (lambda: run("sent", out=full), lambda: compare("sent", ["mts"], out=full, scheduler="serial"),
                 lambda: sweep("sent", {"a": [0.2]}, out=full, scheduler="serial")):
        with pytest.raises(OutputFolderError, match=r"not empty \(1 entry: notes.txt\); pass overwrite=True"):
            call()
    assert os.listdir(full) == ["notes.txt"] and (full / "notes.txt").read_text() == "mine"


# --- item 6: reusing a folder -------------------------------------------------------------------
def test_non_empty_out_is_refused_and_overwrite_removes_the_stale_files(tmp_path, capsys):
    out = tmp_path / "o"
    assert main(["run", "sent", *SENT, "--steps", "2", "--quiet", "--out", str(out)]) == 0
    assert sorted(p.name for p in (out / "fields").iterdir()) == [f"step_000{k}.vtu" for k in range(3)]
    (out / "notes.txt").write_text("mine")
    (out / "fields" / "mine.vtu").write_text("mine")
    capsys.readouterr()

    assert main(["run", "sent", *SENT, "--steps", "1", "--quiet", "--out", str(out)]) == 2
    err = _one_line(capsys.readouterr().err)
    assert f"--out '{out}': the folder is not empty" in err and "pass --overwrite" in err
    assert _steps(out) == [0, 1, 2]                          # untouched

    assert main(["run", "sent", *SENT, "--steps", "1", "--quiet", "--overwrite", "--out", str(out)]) == 0
    assert _steps(out) == [0, 1]
    assert sorted(p.name for p in (out / "fields").iterdir()) == ["mine.vtu", "step_0000.vtu", "step_0001.vtu"]
    series = json.loads((out / "fields.vtu.series").read_text())
    assert [f["name"] for f in series["files"]] == ["fields/step_0000.vtu", "fields/step_0001.vtu"]
    assert (out / "notes.txt").read_text() == "mine"         # not crackkit's: kept
    assert _summary(out)["last_step"] == 1


def test_clear_outputs_removes_crackkit_files_only(tmp_path):
    from crackkit.io.runfiles import clear_outputs

    for name in ("sweep.csv", "sweep.json", "sweep_paths.png", "history.csv", "notes.txt",
                 "000_a-0.2/summary.json", "000_a-0.2/history.csv", "000_a-0.2/fields/step_0000.vtu",
                 "001_a-0.3/history.csv", "001_a-0.3/my_plot.png", "data/history.csv.bak", "data/step_0000.vtu"):
        p = tmp_path / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text("x")
    clear_outputs(tmp_path)
    left = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*"))
    assert left == ["001_a-0.3", "001_a-0.3/my_plot.png", "data", "data/history.csv.bak", "data/step_0000.vtu",
                    "notes.txt"]


def test_sweep_overwrite_removes_the_folders_of_jobs_no_longer_in_the_grid(tmp_path):
    from crackkit.app.sweep import sweep

    kw = dict(parameters=SENT_PARAMS, scheduler="serial", steps=0, fields=False, plots=False, out=tmp_path / "s")
    sweep("sent", {"a": [0.2, 0.3]}, **kw)
    assert (tmp_path / "s" / "001_a-0.3" / "summary.json").exists()
    res = sweep("sent", {"a": [0.25]}, overwrite=True, **kw)
    assert not res.failed
    assert sorted(os.listdir(tmp_path / "s")) == ["000_a-0.25", "sweep.csv", "sweep.json",
                                                  "sweep_force_displacement.png", "sweep_paths.png"]


# --- item 7: runs that stop part-way ------------------------------------------------------------
def test_ctrl_c_in_a_growth_run_keeps_the_steps_writes_summary_and_plots_exit_130(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(ProgressBar, "__call__", _raise_at(2, KeyboardInterrupt()))
    out = tmp_path / "o"
    assert main(["run", "sent", *SENT, "--steps", "6", "--no-fields", "--out", str(out)]) == 130
    assert _one_line(capsys.readouterr().err) == "crackkit: interrupted"
    s = _summary(out)
    assert s["stop_reason"] == "interrupted" and s["last_step"] == 2 and s["problem"] == "sent"
    assert _steps(out) == [0, 1, 2]
    for png in ("path.png", "sif_angles.png"):
        assert (out / png).stat().st_size > 0
    with open(out / "path.csv") as f:
        assert len(list(csv.DictReader(f))) == 4              # the initial crack and the two steps grown


@pytest.mark.parametrize("exc,code", [(RuntimeError("injected\nsecond line"), 1),
                                      (SolverError("injected\nsecond line"), 2)])
def test_an_error_in_a_growth_run_is_one_line_and_summary_says_where(exc, code, tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(ProgressBar, "__call__", _raise_at(1, exc))
    out = tmp_path / "o"
    assert main(["run", "sent", *SENT, "--steps", "6", "--no-fields", "--out", str(out)]) == code
    err = _one_line(capsys.readouterr().err)
    assert err.endswith("injected second line") and (code == 2 or "RuntimeError" in err), err
    s = _summary(out)
    assert s["stop_reason"] == f"failed at step 1: {type(exc).__name__}: injected second line"
    assert s["last_step"] == 1 and _steps(out) == [0, 1]
    assert (out / "sif_angles.png").stat().st_size > 0


def _interrupt_after(calls: int, exc: BaseException | None = None):
    n = {"calls": 0}

    def progress(step, total, message=""):
        n["calls"] += 1
        if n["calls"] >= calls:
            raise exc if exc is not None else KeyboardInterrupt()

    return progress


def test_ctrl_c_in_a_cohesive_run(tmp_path):
    from crackkit.app.api import run

    with pytest.raises(KeyboardInterrupt):
        run("dcb", parameters={"opening": 0.5}, steps=4, out=tmp_path, progress=_interrupt_after(2))
    s = _summary(tmp_path)
    assert s["stop_reason"] == "interrupted" and s["analysis"] == "cohesive"
    assert s["last_step"] == max(_steps(tmp_path)) == 2      # the start and two increments
    for png in ("force_displacement.png", "energy.png", "path.png"):
        assert (tmp_path / png).stat().st_size > 0


def test_ctrl_c_in_a_contact_run(tmp_path):
    from crackkit.app.api import run

    with pytest.raises(KeyboardInterrupt):
        run("sliding-block", out=tmp_path, fields=False, progress=_interrupt_after(2))
    s = _summary(tmp_path)
    assert s["stop_reason"] == "interrupted" and s["problem"] == "sliding-block"
    assert s["last_step"] == max(_steps(tmp_path)) == s["steps"] == 2


def test_an_error_in_a_contact_growth_run(tmp_path):
    from crackkit.analyses.contact_growth import grow_contact
    from crackkit.problems.wedge_growth import WedgeGrowth

    with pytest.raises(RuntimeError, match="injected"):
        grow_contact(WedgeGrowth(), insertions=1, criterion="mts", out=tmp_path,
                     progress=_interrupt_after(1, RuntimeError("injected")))
    s = _summary(tmp_path)
    assert s["stop_reason"] == ("failed at row 2 (last converged: step 1, step, t = 0.1, penetration = 0.01): "
                                "RuntimeError: injected") and s["last_step"] == 1
    assert (tmp_path / "path.png").stat().st_size > 0


def test_ctrl_c_before_the_first_step_still_leaves_a_summary(tmp_path, monkeypatch, capsys):
    import crackkit.analyses.cohesive_growth as cohesive

    def interrupted(*a, **k):
        raise KeyboardInterrupt

    monkeypatch.setattr(cohesive, "_build_model", interrupted)     # Ctrl-C while the first mesh is built
    out = tmp_path / "o"
    assert main(["run", "dcb", "--quiet", "--out", str(out)]) == 130
    assert _one_line(capsys.readouterr().err) == "crackkit: interrupted"
    s = _summary(out)
    assert s["stop_reason"] == "interrupted" and s["last_step"] is None and s["problem"] == "dcb"


def test_ctrl_c_in_a_sweep_writes_the_jobs_done(tmp_path):
    from crackkit.app.sweep import sweep

    with pytest.raises(KeyboardInterrupt):
        sweep("sent", {"a": [0.2, 0.3, 0.4]}, parameters=SENT_PARAMS, scheduler="serial", steps=0, fields=False,
              plots=False, out=tmp_path, progress=_interrupt_after(1))
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert data["stop_reason"] == "interrupted"
    assert [j["status"] for j in data["jobs"]] == ["done", "not run", "not run"]
    with open(tmp_path / "sweep.csv") as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["done", "not run", "not run"]
    assert (tmp_path / "000_a-0.2" / "summary.json").exists() and not (tmp_path / "001_a-0.3").exists()


def test_sigint_to_a_running_crackkit_run(tmp_path):
    """A real Ctrl-C: SIGINT to a ``crackkit run`` subprocess once two steps are on disk."""
    out = tmp_path / "o"
    # da 0.0005: 400 steps take the crack from 0.3 to 0.5 of the width, so the run cannot end on its own
    # before the signals (with da 0.02 it ran out of ligament after ~34 fast steps, once before the signal)
    proc = subprocess.Popen([sys.executable, "-m", "crackkit", "run", "sent", *SENT, "--da", "0.0005",
                             "--steps", "400", "--no-fields", "--quiet", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            # a user's shell: Ctrl-C at its default; a test before this one (a Dask cluster) may
                            # have left SIGINT ignored in this process, and an ignored SIGINT is inherited
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:
            if (out / "history.csv").exists() and len(_steps(out)) >= 2:
                break
            time.sleep(0.05)
        assert proc.poll() is None, proc.communicate()
        # Ctrl-C; a second one if the run has not stopped within 5 s (a user's second press): a signal that
        # lands while gmsh meshes may be taken by gmsh's own handler (crackkit.mesh puts Python's back after)
        proc.send_signal(signal.SIGINT)
        try:
            _, err = proc.communicate(timeout=5)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGINT)
            _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert _one_line(err) == "crackkit: interrupted"
    s = _summary(out)
    assert s["stop_reason"] == "interrupted" and s["last_step"] == max(_steps(out)) >= 1
    assert (out / "path.png").exists() and (out / "sif_angles.png").exists()


def test_interrupted_compare_writes_the_table_of_what_finished(tmp_path, monkeypatch):
    """Ctrl-C during the second of two compared runs: compare.csv/json hold the first and say why the other is missing."""
    import crackkit.app.api as app_api

    done = {"criterion": "mts", "history": [], "paths": [[[0.0, 0.0], [0.5, 0.1]]],
            "summary": {"steps": 1, "stop_reason": "steps", "final_length": [0.5], "wall_time": 0.1}}
    calls = []

    def fake_run_one(kwargs):
        calls.append(kwargs["criterion"])
        if kwargs["criterion"] == "msed":
            raise KeyboardInterrupt
        return done

    monkeypatch.setattr(app_api, "_run_one", fake_run_one)
    out = tmp_path / "cmp"
    with pytest.raises(KeyboardInterrupt):
        app_api.compare("sent", ["mts", "msed"], out=out, scheduler="serial")
    assert calls == ["mts", "msed"]
    with open(out / "compare.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["criterion"] for r in rows] == ["mts", "msed"]
    assert rows[0]["stop_reason"] == "steps" and rows[1]["stop_reason"] == "not finished: interrupted"
    assert (out / "compare_paths.png").exists()


def test_interrupted_static_run_leaves_its_folder_and_summary(tmp_path, monkeypatch):
    """A static (cantilever) solve stopped by Ctrl-C: the folder exists with summary.json saying why."""
    import crackkit.analyses.static as static
    from crackkit.api import run

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(static, "solve", interrupted)
    out = tmp_path / "static"
    with pytest.raises(KeyboardInterrupt):
        run("cantilever", out=out, fields=False)
    assert json.loads((out / "summary.json").read_text())["stop_reason"] == "interrupted"
