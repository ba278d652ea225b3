"""Parameter tables of components, generated from the declarations that validate them.

One declaration drives validation, ``crackkit show`` and ``docs/problems.md``:

* a problem (or any component) with a ``parameters`` table of
  :class:`~crackkit.problems.base.Param` is described from that table, the
  same one :class:`~crackkit.problems.base.Problem` validates ``--set``
  against;
* criteria, cohesive laws and materials are validated by their constructors:
  the names and defaults come from the constructor's signature (the same one
  :meth:`crackkit.registry.Registry.create` checks keys against), the type,
  description and range from the class's numpydoc ``Parameters`` section
  (the first entry along the MRO that is not a "See ..." reference).

``python -m crackkit.app.paramdoc docs/problems.md`` rewrites the generated
blocks of the problem reference (``--check``: exit 1 if they are stale);
``crackkit show --markdown NAME`` prints one table.
"""
from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path
from typing import Any, Sequence
import difflib
import argparse

from ..errors import ParameterError, UnknownNameError
from ..plugin.manager import components
from ..problems.base import Param, _kind_of

__all__ = ["KINDS", "resolve_kind", "find_component", "parameter_table", "markdown_table", "text_table",
           "render_problems_doc", "main"]

#: user-facing kind -> registry attribute of :class:`crackkit.plugin.manager.Components`
KINDS: dict[str, str] = {"criterion": "criteria", "law": "cohesive_laws", "material": "materials",
                         "problem": "problems"}

_ALIASES = {**{k: k for k in KINDS}, **{v: k for k, v in KINDS.items()}, "cohesive-law": "law",
            "cohesive_law": "law", "laws": "law"}

#: markers of a generated block in a Markdown file
BEGIN = "<!-- BEGIN parameters {name} (generated: python -m crackkit.app.paramdoc docs/problems.md) -->"
END = "<!-- END parameters {name} -->"
_BLOCK = re.compile(r"<!-- BEGIN parameters (?P<name>[\w.-]+) .*?-->\n.*?<!-- END parameters (?P=name) -->",
                    re.S)


def resolve_kind(kind: str) -> str:
    """``"criterion"``, ``"criteria"``, ... -> the singular kind (``criterion|law|material|problem``).

    Raises
    ------
    ParameterError
        For an unknown kind.
    """
    k = _ALIASES.get(str(kind).strip().lower())
    if k is None:
        raise ParameterError("--kind", kind, "one of " + ", ".join(KINDS))
    return k


def find_component(name: str, kind: str | None = None) -> tuple[str, type]:
    """The kind and class of the component ``name`` (of ``kind`` if given).

    Raises
    ------
    UnknownNameError
        When no registry (or not the one of ``kind``) knows the name; lists the known names.
    ParameterError
        When the name is registered in more than one kind and ``kind`` is not given.
    """
    comps = components()
    if kind is not None:
        k = resolve_kind(kind)
        return k, comps.kind(KINDS[k]).get(name)
    hits = [k for k, reg in KINDS.items() if name in comps.kind(reg)]
    if len(hits) > 1:
        raise ParameterError("NAME", name, "a single kind: it names a " + " and a ".join(hits)
                             + "; choose one with --kind " + "|".join(hits))
    if hits:
        return hits[0], comps.kind(KINDS[hits[0]]).get(name)

    known = sorted({n for reg in KINDS.values() for n in comps.kind(reg).names()})
    close = difflib.get_close_matches(str(name), known, n=1, cutoff=0.5)
    raise UnknownNameError("components", str(name), known, close[0] if close else None)


# --- the tables ----------------------------------------------------------------------
def parameter_table(kind: str, name: str) -> list[dict[str, Any]]:
    """Every parameter of the component ``name`` of ``kind``, in declaration order.

    Parameters
    ----------
    kind : {"criterion", "law", "material", "problem"}
        The component kind (plural registry names are accepted too).
    name : str
        The registered name.

    Returns
    -------
    list of dict
        One dict per parameter: ``name``, ``type`` (``float``, ``int``,
        ``bool``, ``str``), ``default`` (``None``: derived or not set),
        ``allowed`` (range or choices, ``""`` if anything of the type goes)
        and ``doc`` (one line).

    Raises
    ------
    UnknownNameError
        For a name that is not registered as that kind.
    """
    _, cls = find_component(name, kind)
    return component_parameters(cls)


def component_parameters(cls: type) -> list[dict[str, Any]]:
    """The parameter rows of a component class (see :func:`parameter_table`)."""
    declared = getattr(cls, "parameters", None)
    if isinstance(declared, dict) and all(isinstance(p, Param) for p in declared.values()):
        return [_param_row(k, p) for k, p in declared.items()]
    return _signature_rows(cls)


def _param_row(key: str, p: Any) -> dict[str, Any]:
    kind = p.kind or ("str" if p.choices is not None else _kind_of(p.default))
    if p.choices is not None:
        allowed = ", ".join(str(c) for c in p.choices)
    elif kind == "bool":
        allowed = "true, false"
    else:
        allowed = _bounds(p.gt, p.ge, p.lt, p.le, integer=kind == "int") or \
            {"float": "any number", "int": "any integer"}.get(kind, "")
    if p.optional:
        allowed = f"{allowed}, or auto" if allowed else "auto or a value"
    text = "auto" if (p.default is None and p.optional) else format_default(p.default)
    return {"name": key, "type": kind, "default": p.default, "default_text": text, "allowed": allowed,
            "doc": p.doc}


def _bounds(gt, ge, lt, le, integer: bool = False) -> str:
    def g(x: float) -> str:
        return f"{x:g}"

    lower = f"> {g(gt)}" if gt is not None else (f">= {g(ge)}" if ge is not None else "")
    upper = f"< {g(lt)}" if lt is not None else (f"<= {g(le)}" if le is not None else "")
    text = ", ".join(b for b in (lower, upper) if b)
    if integer:
        return f"integer {text}".strip()
    return text


def _signature_rows(cls: type) -> list[dict[str, Any]]:
    try:
        sig = inspect.signature(cls)
    except (TypeError, ValueError):
        return []
    docs = _numpydoc_parameters(cls)
    rows = []
    for p in sig.parameters.values():
        if p.kind not in (inspect.Parameter.POSITIONAL_OR_KEYWORD, inspect.Parameter.KEYWORD_ONLY):
            continue
        default = None if p.default is inspect.Parameter.empty else p.default
        typ, desc = docs.get(p.name, ("", ""))
        choices = re.match(r"\s*\{([^}]*)\}", typ)
        if choices:
            allowed = ", ".join(c.strip().strip("'\"") for c in choices.group(1).split(","))
        elif isinstance(default, bool) or typ.startswith("bool"):
            allowed = "true, false"
        else:
            allowed = _range_from_text(desc)
        kind = ("str" if choices else typ.split(",")[0].strip().split(" ")[0]) if typ else \
            ("float" if default is None else type(default).__name__)
        text = "required" if p.default is inspect.Parameter.empty else \
            ("none" if default is None else format_default(default))
        rows.append({"name": p.name, "type": kind or "float", "default": default, "default_text": text,
                     "allowed": allowed, "doc": desc})
    return rows


def _numpydoc_parameters(cls: type) -> dict[str, tuple[str, str]]:
    """``{name: (type, one-line description)}`` from the numpydoc ``Parameters`` sections along the MRO."""
    out: dict[str, tuple[str, str]] = {}
    for klass in inspect.getmro(cls):
        for names, typ, desc in _parse_parameters(inspect.getdoc(klass) or ""):
            for n in names:
                if n not in out or (out[n][1].startswith("See ") and not desc.startswith("See ")):
                    out[n] = (typ, desc)
    return out


def _parse_parameters(doc: str) -> list[tuple[list[str], str, str]]:
    lines = doc.splitlines()
    entries: list[tuple[list[str], str, str]] = []
    try:
        start = next(i for i in range(len(lines) - 1)
                     if lines[i].strip() == "Parameters" and set(lines[i + 1].strip()) == {"-"})
    except StopIteration:
        return entries
    i = start + 2
    current: list | None = None
    while i < len(lines):
        line = lines[i]
        if i + 1 < len(lines) and line.strip() and set(lines[i + 1].strip()) == {"-"} and \
                not line.startswith(" "):
            break  # next section
        if line and not line.startswith(" "):
            head, _, typ = line.partition(" : ")
            names = [n.strip().lstrip("*") for n in head.split(",") if n.strip()]
            current = [names, typ.strip(), []]
            entries.append(current)  # type: ignore[arg-type]
        elif current is not None and line.strip():
            current[2].append(line.strip())
        i += 1
    return [(n, t, _one_line(" ".join(d))) for n, t, d in entries]


def _one_line(text: str) -> str:
    text = text.replace("``", "").replace(":class:", "").replace(":func:", "").replace("`", "")
    text = re.sub(r"~crackkit\.[\w.]+\.(\w+)", r"\1", text)
    return text.strip()


def _range_from_text(desc: str) -> str:
    """Clauses of a description that state a range (``> 0``, ``-1 < nu < 0.5``)."""
    clauses = [c.strip() for c in re.split(r"[();]|,\s|\.\s|\.$", desc)]
    found = [c for c in clauses if re.match(r"[<>]=?\s", c) or re.match(r"-?[\d.]+\s*<=?\s*\w+\s*<=?\s*\S+$", c)]
    return ", ".join(dict.fromkeys(found))


# --- rendering -------------------------------------------------------------------------
def format_default(value: Any) -> str:
    """A default as a user types it (``true``, ``0.3``, ``strain``; ``none`` for None)."""
    if value is None:
        return "none"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


def _default_text(row: dict[str, Any]) -> str:
    return row.get("default_text") or format_default(row["default"])


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|")


def markdown_table(rows: Sequence[dict[str, Any]]) -> str:
    """A Markdown table (``key | default | allowed | meaning``) of :func:`parameter_table` rows."""
    out = ["| key | default | allowed | meaning |", "|---|---|---|---|"]
    for r in rows:
        out.append(f"| `{r['name']}` | {_cell(_default_text(r))} | {_cell(r['allowed'])} "
                   f"| {_cell(r['doc'])} |")
    return "\n".join(out)


def text_table(rows: Sequence[dict[str, Any]]) -> str:
    """Aligned plain-text lines, one per parameter: name, default, allowed, description."""
    if not rows:
        return "  (no parameters)"
    w0 = max([3] + [len(r["name"]) for r in rows])
    w1 = max([7] + [len(_default_text(r)) for r in rows])
    w2 = max([7] + [len(r["allowed"]) for r in rows])
    lines = [f"  {'key':<{w0}}  {'default':<{w1}}  {'allowed':<{w2}}  meaning"]
    for r in rows:
        lines.append(f"  {r['name']:<{w0}}  {_default_text(r):<{w1}}  {r['allowed']:<{w2}}  "
                     f"{r['doc']}".rstrip())
    return "\n".join(lines)


def problem_block(name: str) -> str:
    """The generated block of problem ``name`` for ``docs/problems.md`` (markers included)."""
    return "\n".join([BEGIN.format(name=name), markdown_table(parameter_table("problem", name)),
                      END.format(name=name)])


def render_problems_doc(text: str) -> str:
    """``text`` with every generated parameter block replaced by the current tables."""
    return _BLOCK.sub(lambda m: problem_block(m.group("name")), text)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m crackkit.app.paramdoc [--check] FILE...``: regenerate (or check) the parameter blocks."""
    p = argparse.ArgumentParser(prog="python -m crackkit.app.paramdoc", description=main.__doc__,
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("files", nargs="+", help="Markdown files with generated parameter blocks")
    p.add_argument("--check", action="store_true", help="only report stale files (exit 1), do not write")
    args = p.parse_args(argv)
    stale = []
    for f in map(Path, args.files):
        old = f.read_text()
        new = render_problems_doc(old)
        if new != old:
            stale.append(str(f))
            if not args.check:
                f.write_text(new)
    if stale:
        print(("stale: " if args.check else "rewrote: ") + ", ".join(stale), file=sys.stderr)
    return 1 if (stale and args.check) else 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
