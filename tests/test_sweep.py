"""``crackkit sweep``: grids of parameters x criteria on a process pool, failures kept apart."""
from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os

import pytest

from crackkit.errors import GeometryError, ParameterError
from crackkit.problems.sent import SENT
from crackkit.app.sweep import grid, sweep


def _tada(a: float, W: float = 1.0, sigma: float = 1.0) -> float:
    """Tada, Paris & Irwin 2.11 for the SENT strip."""
    r = a / W
    t = math.pi * r / 2
    F = math.sqrt(math.tan(t) / t) * (0.752 + 2.02 * r + 0.37 * (1 - math.sin(t)) ** 3) / math.cos(t)
    return sigma * math.sqrt(math.pi * a) * F


def test_grid_is_the_cartesian_product_in_order():
    jobs = grid({"a": [0.2, 0.3], "beta": [1, 2, 3]}, ["mts", "msed"])
    assert len(jobs) == 12
    assert [j.index for j in jobs] == list(range(12))
    assert jobs[0].values == {"a": 0.2, "beta": 1} and jobs[0].criterion == "mts"
    assert jobs[1].values == {"a": 0.2, "beta": 1} and jobs[1].criterion == "msed"
    assert jobs[-1].values == {"a": 0.3, "beta": 3} and jobs[-1].criterion == "msed"
    assert len({j.name for j in jobs}) == 12                    # one folder per job
    with pytest.raises(ParameterError, match="beta"):
        grid({"beta": []})
    with pytest.raises(ParameterError, match="a=0.3"):
        grid({"a": 0.3})


def test_process_pool_sweep_matches_the_handbook_and_writes_its_files(tmp_path):
    res = sweep("sent", {"a": ["0.2", "0.4"]}, criteria=["mts", "msed"], parameters={"h_tip": 0.004},
                out=tmp_path, workers=2, scheduler="process", steps=1, fields=False)
    assert not res.failed and len(res.records) == 4
    with open(tmp_path / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    assert [r["job"] for r in rows] == [j.name for j in res.jobs]          # grid order
    for r in rows:
        a = float(r["a"])
        assert float(r["K_I_first"]) == pytest.approx(_tada(a), rel=0.01)
        assert abs(float(r["K_II_first"])) < 1e-3 * float(r["K_I_first"])  # symmetric: mode I
        assert abs(float(r["tip_y"])) < 1e-4                                 # straight growth (W = 1)
        assert (tmp_path / r["job"] / "history.csv").exists()
    assert {r["criterion"] for r in rows} == {"mts", "msed"}
    data = json.loads((tmp_path / "sweep.json").read_text())
    assert len(data["jobs"]) == 4 and data["jobs"][0]["status"] == "done"
    assert (tmp_path / "sweep_paths.png").stat().st_size > 0


class _Fragile(SENT):
    """A SENT whose geometry cannot be built for long cracks (a failure at run time, after validation)."""

    name = "sent-fragile"

    def domain(self):
        if self.a > 0.35:
            raise GeometryError("sent-fragile: no domain for a > 0.35 (test)")
        return super().domain()


@pytest.fixture
def fragile():
    from crackkit.plugin.manager import components

    comps = components()
    if "sent-fragile" not in comps.problems:
        comps.problems.add(_Fragile)
    return "sent-fragile"


def test_a_failed_job_is_recorded_and_the_others_go_on(tmp_path, fragile):
    from crackkit.app.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["sweep", fragile, "--vary", "a=0.2,0.4,0.3", "--steps", "1", "--no-fields", "--quiet",
                     "--scheduler", "serial", "--json", "--out", str(tmp_path)])
    assert code == 1                                            # some job failed
    jobs = json.loads(buf.getvalue())["jobs"]
    assert [j["status"] for j in jobs] == ["done", "failed", "done"]
    assert "a > 0.35" in jobs[1]["stop_reason"]
    with open(tmp_path / "sweep.csv") as f:
        assert [r["status"] for r in csv.DictReader(f)] == ["done", "failed", "done"]


def test_bad_values_are_refused_before_any_work(tmp_path):
    out = tmp_path / "never"
    with pytest.raises(ParameterError, match="a=-0.1"):
        sweep("sent", {"a": [0.2, -0.1]}, out=out, scheduler="serial")
    assert not out.exists()
    from crackkit.app.cli_run import parse_vary

    assert parse_vary(["c=0, 16,32", "E=1"]) == {"c": ["0", "16", "32"], "E": ["1"]}
    with pytest.raises(ParameterError, match="vary"):
        parse_vary(["c"])


def test_dask_sweep_runs_on_a_local_cluster_of_worker_processes(tmp_path):
    """A real ``LocalCluster`` (two worker processes): the jobs run there and agree with Tada."""
    from distributed import Client, LocalCluster, get_task_stream

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        pids = set(client.run(os.getpid).values())
        assert len(pids) == 2 and os.getpid() not in pids          # two separate worker processes
        with get_task_stream(client) as stream:
            res = sweep("sent", {"a": [0.3, 0.4]}, criteria=["mts"], out=tmp_path, scheduler="dask",
                        address=cluster.scheduler_address, steps=1, fields=False)
        assert len({t["worker"] for t in stream.data}) >= 1 and len(stream.data) >= 2
    assert not res.failed and len(res.records) == 2
    with open(tmp_path / "sweep.csv") as f:
        rows = list(csv.DictReader(f))
    for r in rows:                                                  # measured within 0.2 % of Tada 2.11
        assert float(r["K_I_first"]) == pytest.approx(_tada(float(r["a"])), rel=5e-3)


def test_config_file_holds_the_grid(tmp_path):
    from crackkit.app.cli import main

    cfg = tmp_path / "s.toml"
    cfg.write_text('problem = "sent"\nsteps = 1\nfields = false\n[vary]\na = [0.25, 0.35]\n')
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        code = main(["sweep", "--config", str(cfg), "--scheduler", "serial", "--quiet", "--json",
                     "--out", str(tmp_path / "o")])
    assert code == 0
    jobs = json.loads(buf.getvalue())["jobs"]
    assert [float(j["a"]) for j in jobs] == [0.25, 0.35]
    for j in jobs:
        assert float(j["K_I_first"]) == pytest.approx(_tada(float(j["a"])), rel=0.01)
