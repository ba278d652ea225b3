"""The plug-in system: registration, lookup errors, entry points, broken plug-ins."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import warnings
from importlib import metadata

import pytest

import crackkit
from crackkit.errors import RegistrationError, UnknownNameError
from crackkit.plugin.manager import KINDS, PluginLoadWarning, collect, make_plugin_manager
from crackkit.registry import Registry
from crackkit.fracture.tip import TipState


def test_builtins_registered_through_the_public_hooks():
    comps = collect(make_plugin_manager(autoload=False))
    assert {"mts", "msed", "merr"} <= set(comps.criteria.names())
    assert {"sent", "center-crack"} <= set(comps.problems.names())
    assert "linear-elastic" in comps.materials.names()
    assert comps.criteria.source("mts").startswith("crackkit.builtin")


def test_taken_name_names_both_sources():
    reg = Registry("criteria")

    class A:
        name = "same"

    class B:
        name = "same"

    reg.add(A, source="first-plugin")
    with pytest.raises(RegistrationError) as e:
        reg.add(B, source="second-plugin")
    assert "first-plugin" in str(e.value) and "second-plugin" in str(e.value)


def test_unknown_name_lists_known_and_suggests():
    comps = collect(make_plugin_manager(autoload=False))
    with pytest.raises(UnknownNameError) as e:
        comps.criteria.get("msde")
    msg = str(e.value)
    assert "'msed'" in msg and "mts" in msg and "merr" in msg


def test_component_without_name_is_rejected():
    with pytest.raises(RegistrationError):
        Registry("criteria").add(type("NoName", (), {}))


def test_extra_plugin_object_registers_like_a_third_party():
    class Forty:
        name = "forty"

        def kink_angle(self, tip):
            return math.radians(40)

    class Plugin:
        @staticmethod
        @crackkit.hookimpl
        def crackkit_register_criteria(registry):
            registry.add(Forty)

    comps = collect(make_plugin_manager(autoload=False, extra=[Plugin]))
    assert comps.criteria.create("forty").kink_angle(TipState.from_k(1, 0)) == pytest.approx(math.radians(40))


def test_broken_entry_point_warns_and_the_rest_load(monkeypatch):
    good = list(metadata.entry_points(group="crackkit"))
    broken = metadata.EntryPoint(name="broken-one", value="crackkit_no_such_module_xyz", group="crackkit")
    monkeypatch.setattr("crackkit.plugin.manager._entry_points", lambda: [broken, *good])
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        pm = make_plugin_manager(autoload=True)
    msgs = [str(w.message) for w in rec if issubclass(w.category, PluginLoadWarning)]
    assert any("broken-one" in m for m in msgs)
    assert "mts" in collect(pm).criteria.names()


def test_disable_autoload(monkeypatch, thirty_plugin):
    monkeypatch.setenv("CRACKKIT_DISABLE_PLUGIN_AUTOLOAD", "1")
    comps = collect(make_plugin_manager())
    assert "thirty" not in comps.criteria.names()


def test_third_party_package_discovered_listed_used(thirty_plugin):
    assert "thirty" in thirty_plugin.criteria.names()
    out = subprocess.run([sys.executable, "-m", "crackkit", "plugins", "--json"], capture_output=True,
                         text=True, check=True)
    data = json.loads(out.stdout)
    assert set(data) == set(KINDS)
    entry = next(c for c in data["criteria"] if c["name"] == "thirty")
    assert "crackkit_thirty" in entry["source"]
    out = subprocess.run([sys.executable, "-m", "crackkit", "kink", "--criterion", "thirty", "--k1", "1",
                          "--k2", "0.5", "--json"], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout)["theta_deg"] == pytest.approx(-30.0)


def test_cli_unknown_criterion_is_one_line_exit_2():
    out = subprocess.run([sys.executable, "-m", "crackkit", "kink", "--criterion", "mtss", "--k1", "1",
                          "--k2", "0"], capture_output=True, text=True)
    assert out.returncode == 2
    assert out.stderr.count("\n") == 1 and "mts" in out.stderr
