"""The command line: JSON outputs, and bad input as one clear line with exit status 2."""
from __future__ import annotations

import json
import math
import subprocess
import sys

import pytest

from crackkit.app.cli import main


def cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "crackkit", *args], capture_output=True, text=True)


def test_kink_json_matches_mts_closed_form(capsys):
    assert main(["kink", "--criterion", "mts", "--k1", "1", "--k2", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    ref = 2 * math.atan((1 - math.sqrt(1 + 8)) / 4)
    assert out["criterion"] == "mts" and out["theta_deg"] == pytest.approx(math.degrees(ref), abs=1e-9)


def test_sif_json_reports_tips_dofs_and_timings(capsys):
    assert main(["sif", "sent", "--set", "a=0.4", "--set", "h=0.1", "--set", "h_tip=0.004", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for key in ("K_I", "K_II", "J", "dofs", "timings", "tips"):
        assert key in out
    assert set(out["timings"]) >= {"mesh", "assembly", "solve", "sif"}
    assert out["K_I"] == pytest.approx(out["reference"]["K_I"], rel=0.01)


@pytest.mark.parametrize("args,needle", [
    (["sif", "sent", "--set", "nu=0.5"], "nu=0.5"),
    (["sif", "sent", "--set", "E=-1"], "E=-1"),
    (["sif", "sent", "--set", "colour=red"], "colour"),
    (["sif", "sent", "--set", "a=2"], "a=2"),
    (["sif", "sent", "--set", "plane=strian"], "plane"),
    (["sif", "snet"], "'sent'"),
    (["run", "sent", "--criterion", "msde", "--steps", "1"], "'msed'"),
    (["kink", "--criterion", "nope", "--k1", "1", "--k2", "0"], "mts"),
    (["kink", "--criterion", "msed", "--k1", "1", "--k2", "0", "--nu", "0.5"], "nu"),
])
def test_bad_input_is_one_line_exit_2(args, needle):
    r = cli(*args)
    assert r.returncode == 2, r.stderr
    assert r.stderr.strip().count("\n") == 0, r.stderr
    assert needle in r.stderr
    assert "Traceback" not in r.stderr


def test_config_file_and_flags(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text('problem = "sent"\nsteps = 1\nda = 0.05\n[parameters]\na = 0.3\nh = 0.1\nh_tip = 0.005\n')
    r = cli("run", "--config", str(cfg), "--steps", "0", "--out", str(tmp_path / "o"), "--json", "--quiet",
            "--no-fields")
    assert r.returncode == 0, r.stderr
    s = json.loads(r.stdout)
    assert s["steps"] == 0 and s["states"] == 1 and s["parameters"]["a"] == 0.3  # --steps 0 overrode the file's 1


def test_invalid_config_fails_before_work(tmp_path):
    cfg = tmp_path / "run.toml"
    cfg.write_text('problem = "sent"\nstepz = 3\n')
    r = cli("run", "--config", str(cfg), "--out", str(tmp_path / "never"))
    assert r.returncode == 2 and "stepz" in r.stderr
    assert not (tmp_path / "never").exists()
    cfg.write_text('problem = "sent"\nda = -1\n')
    r = cli("run", "--config", str(cfg), "--out", str(tmp_path / "never"))
    assert r.returncode == 2 and "da=-1" in r.stderr
    assert not (tmp_path / "never").exists()


def test_compare_runs_each_criterion_in_its_own_process(tmp_path):
    out = tmp_path / "cmp"
    r = cli("compare", "center-crack", "--set", "beta_deg=45", "--set", "W=4", "--set", "H=4", "--set", "h=0.3",
            "--set", "h_tip=0.01", "--set", "a=0.2", "--criteria", "mts,msed", "--da", "0.05", "--steps", "1",
            "--no-fields", "--out", str(out), "--json")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)
    assert [x["criterion"] for x in data["runs"]] == ["mts", "msed"]
    assert (out / "compare.csv").exists() and (out / "compare_paths.png").exists()
    assert (out / "mts" / "history.csv").exists() and (out / "msed" / "history.csv").exists()
    # the criteria kink differently at 45 deg (MTS -53.1, MSED about -48 at nu = 0.3)
    rows = {x["criterion"]: x for x in json.loads((out / "compare.json").read_text())}
    tips = {c: rows[c]["paths"][0][-1] for c in rows}
    assert tips["mts"] != tips["msed"]
