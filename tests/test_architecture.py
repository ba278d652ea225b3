"""The layers: import-linter contracts (no circle, no upward import) and the generated picture."""
from __future__ import annotations

import ast
import importlib.util
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _generator():
    spec = importlib.util.spec_from_file_location("architecture_gen", ROOT / "docs" / "architecture_gen.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_import_contracts_hold():
    """``lint-imports``: no import circle between modules or packages, no import up the layers."""
    done = subprocess.run([sys.executable, "-c", "from importlinter.cli import lint_imports_command as c; c()",
                           "--config", str(ROOT / "pyproject.toml"), "--no-cache"],
                          capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert " 0 broken" in done.stdout


def test_the_layer_picture_in_the_docs_is_the_generated_one():
    gen = _generator()
    assert gen.picture() in (ROOT / "docs" / "architecture.md").read_text(), \
        "docs/architecture.md is stale: run python docs/architecture_gen.py"


def test_every_module_is_in_a_layer():
    """A new top-level module or package must be placed in the layers contract (else nothing checks it)."""
    gen = _generator()
    placed = {m for layer in gen.layer_members() for m in layer}
    aliases = {"growth", "analysis", "tip", "sif", "lefm", "plugins", "hookspecs", "sweep", "cli",
               "criteria"}                                # deprecated aliases, see docs/architecture.md
    aliases |= {"__main__"}                               # python -m crackkit
    src = ROOT / "src" / "crackkit"
    present = {p.stem for p in src.glob("*.py") if p.stem != "__init__"} | \
              {p.name for p in src.iterdir() if (p / "__init__.py").exists()}
    assert present - aliases - placed == set()


@pytest.mark.parametrize("old, new", [
    ("crackkit.growth", "crackkit.analyses.lefm_growth"),
    ("crackkit.analysis", "crackkit.analyses.base"),
    ("crackkit.cohesive.analysis", "crackkit.analyses.cohesive_growth"),
    ("crackkit.continuum.analysis", "crackkit.analyses.static"),
    ("crackkit.contact.analysis", "crackkit.analyses.contact"),
    ("crackkit.contact.growth", "crackkit.analyses.contact_growth"),
    ("crackkit.tip", "crackkit.fracture.tip"),
    ("crackkit.sif", "crackkit.fracture.sif"),
    ("crackkit.lefm", "crackkit.fracture.lefm"),
    ("crackkit.plugins", "crackkit.plugin.manager"),
    ("crackkit.hookspecs", "crackkit.plugin.hookspecs"),
    ("crackkit.sweep", "crackkit.app.sweep"),
    ("crackkit.cli", "crackkit.app.cli"),
    ("crackkit.criteria", "crackkit.fracture.criteria"),
])
def test_moved_modules_keep_their_old_path_with_a_deprecation_warning(old, new):
    saved = sys.modules.pop(old, None)
    try:
        with warnings.catch_warnings(record=True) as rec:
            warnings.simplefilter("always")
            moved = importlib.import_module(old)
        assert moved is importlib.import_module(new)
        assert any(issubclass(w.category, DeprecationWarning) and new in str(w.message) for w in rec)
    finally:
        if saved is not None:
            sys.modules[old] = saved


def test_old_and_new_criteria_paths_give_the_same_classes():
    """The alias of a moved package aliases its submodules too: one module object, one class."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        from crackkit.criteria.base import Criterion as Old
        from crackkit.criteria.mts import MaximumTangentialStress as OldMts
    from crackkit.api import Criterion
    from crackkit.fracture.criteria.mts import MaximumTangentialStress

    assert Old is Criterion and OldMts is MaximumTangentialStress


def test_the_public_namespace_has_what_the_docs_list():
    import crackkit.api as api

    table = (ROOT / "docs" / "api.md").read_text()
    for name in api.__all__:
        assert f"`{name}" in table, name
        assert getattr(api, name) is not None


#: the packages of the engineer who works on contact and the Newton: exempt for now, to be cleaned next
FUNCTION_IMPORTS_EXEMPT = ("contact/", "analyses/contact.py", "analyses/contact_growth.py", "nonlinear/")
#: the comments that allow an import inside a function (on the import's line)
FUNCTION_IMPORTS_ALLOWED = ("# optional dependency", "# deferred: import cost")


def test_no_import_inside_a_function_but_the_documented_ones():
    """Imports sit at module level (so the layers and circles show); inside a function only an optional
    dependency or a documented import-cost deferral, each marked on its line."""
    src = ROOT / "src" / "crackkit"
    found = []
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src).as_posix()
        if rel.startswith(FUNCTION_IMPORTS_EXEMPT):
            continue
        text = path.read_text()
        lines = text.splitlines()
        for fn in ast.walk(ast.parse(text)):
            if not isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef)):
                continue
            for node in ast.walk(fn):
                if isinstance(node, (ast.Import, ast.ImportFrom)) and \
                        not any(c in lines[node.end_lineno - 1] for c in FUNCTION_IMPORTS_ALLOWED):
                    found.append(f"{rel}:{node.lineno} ({fn.name}): {lines[node.lineno - 1].strip()}")
    assert not found, "imports inside functions (move them up, or mark one " \
                      f"{' or '.join(map(repr, FUNCTION_IMPORTS_ALLOWED))}):\n" + "\n".join(sorted(set(found)))
