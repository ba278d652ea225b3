"""Shared test set-up: the Hypothesis profiles and the test plug-in distributions under tests/plugins/.

Hypothesis profiles (``HYPOTHESIS_PROFILE``):

``ci`` (the default)
    Derandomised (the examples are a fixed function of each test) and no example
    database, so that the suite gives the same verdict on every machine and every run.
``explore``
    Random examples with the local database in ``.hypothesis/`` (git-ignored), for
    finding new failures: ``HYPOTHESIS_PROFILE=explore python -m pytest tests``.

The test plug-ins are never installed into the running environment: each is copied into a
temporary folder with a ``*.dist-info`` (``METADATA`` and ``entry_points.txt`` read from its
``pyproject.toml``), which is put on ``sys.path`` (and on ``PYTHONPATH`` for the command-line
subprocesses) for the tests that use it, so that ``importlib.metadata`` discovers it exactly as
an installed distribution.
"""
from __future__ import annotations

import atexit
import importlib
import os
import platform
import shutil
import sys
import tempfile
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings
from hypothesis.configuration import set_hypothesis_home_dir

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

settings.register_profile("ci", derandomize=True, database=None, deadline=None, print_blob=True,
                          suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", deadline=None, suppress_health_check=[HealthCheck.too_slow])
HYPOTHESIS_PROFILE = os.environ.get("HYPOTHESIS_PROFILE", "ci")
settings.load_profile(HYPOTHESIS_PROFILE)
if HYPOTHESIS_PROFILE == "ci":  # no database, and no cache of constants left in the source tree either
    _HYPOTHESIS_HOME = tempfile.mkdtemp(prefix="crackkit-hypothesis-")
    set_hypothesis_home_dir(_HYPOTHESIS_HOME)
    atexit.register(shutil.rmtree, _HYPOTHESIS_HOME, ignore_errors=True)

PLUGINS = Path(__file__).parent / "plugins"

# -- nothing is skipped unless it is on this list -------------------------------------------------
#: MKL PARDISO (pypardiso) has wheels for x86-64 only; ``pip install -e ".[test]"`` installs it there.
PARDISO_WHEELS = platform.machine().lower() in ("x86_64", "amd64")

#: The only skips allowed: ``reason prefix -> whether it may skip on this machine``. Any other skip
#: (a missing optional dependency that ``.[test]`` installs, say) fails the test run.
ALLOWED_SKIPS = {
    "pypardiso/MKL not available": not PARDISO_WHEELS,
}


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Turn a skip that is not allowed here (see ``ALLOWED_SKIPS``) into a failure that says why."""
    outcome = yield
    report = outcome.get_result()
    if not report.skipped or hasattr(report, "wasxfail"):
        return
    reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
    reason = reason.removeprefix("Skipped: ")
    if any(reason.startswith(prefix) and allowed for prefix, allowed in ALLOWED_SKIPS.items()):
        return
    report.outcome = "failed"
    report.longrepr = (f"skipped ({reason}), which tests/conftest.py does not allow on this machine: "
                       f"install what the test needs (pip install -e \".[test]\") or add the reason to "
                       f"ALLOWED_SKIPS with why")


def make_plugin_site(folder: str, site: Path) -> Path:
    """Lay out the test plug-in ``tests/plugins/<folder>`` as an installed distribution in ``site``.

    Parameters
    ----------
    folder : str
        The plug-in's folder under ``tests/plugins`` (a ``pyproject.toml`` with ``[project]``
        and ``[tool.setuptools]`` ``py-modules`` or ``packages``).
    site : Path
        An empty folder that will be put on ``sys.path``.

    Returns
    -------
    Path
        ``site``, holding the modules or packages and ``<name>-<version>.dist-info``.
    """
    src = PLUGINS / folder
    meta = tomllib.loads((src / "pyproject.toml").read_text())
    project, tool = meta["project"], meta.get("tool", {}).get("setuptools", {})
    for module in tool.get("py-modules", []):
        shutil.copy2(src / f"{module}.py", site / f"{module}.py")
    for package in tool.get("packages", []):
        shutil.copytree(src / package, site / package, ignore=shutil.ignore_patterns("__pycache__"))
    dist = site / f"{project['name'].replace('-', '_')}-{project['version']}.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text(
        f"Metadata-Version: 2.1\nName: {project['name']}\nVersion: {project['version']}\n")
    lines = []
    for group, entries in project.get("entry-points", {}).items():
        lines.append(f"[{group}]")
        lines += [f"{name} = {value}" for name, value in entries.items()]
    (dist / "entry_points.txt").write_text("\n".join(lines) + "\n")
    return site


class PluginOnPath:
    """Context that puts a plug-in site on ``sys.path`` and ``PYTHONPATH`` and takes it off again."""

    def __init__(self, site: Path, modules: tuple[str, ...]):
        self.site, self.modules = str(site), modules
        self._pythonpath: str | None = None

    def __enter__(self):
        from crackkit.plugin.manager import components

        sys.path.insert(0, self.site)
        self._pythonpath = os.environ.get("PYTHONPATH")
        os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (self.site, self._pythonpath) if p)
        importlib.invalidate_caches()
        return components(refresh=True)

    def __exit__(self, *exc):
        from crackkit.plugin.manager import components

        sys.path.remove(self.site)
        if self._pythonpath is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = self._pythonpath
        for name in self.modules:
            sys.modules.pop(name, None)
        importlib.invalidate_caches()
        components(refresh=True)
        return False


@pytest.fixture(scope="session")
def thirty_plugin(tmp_path_factory):
    """The third-party criterion 'thirty', discoverable as the distribution ``crackkit-thirty``."""
    site = make_plugin_site("thirty_criterion", tmp_path_factory.mktemp("site_thirty"))
    with PluginOnPath(site, ("crackkit_thirty",)) as comps:
        yield comps


@pytest.fixture(scope="module")
def mooney_rivlin(tmp_path_factory):
    """The example material plug-in 'mooney-rivlin', as the distribution ``crackkit-mooney-rivlin``."""
    site = make_plugin_site("mooney_rivlin", tmp_path_factory.mktemp("site_mooney"))
    with PluginOnPath(site, ("crackkit_mooney_rivlin",)) as comps:
        yield comps
