"""The output folder of a run, compare or sweep: checked before the work, cleared on request, and the summary.

* :func:`check_out` runs before any work starts: the folder must be
  creatable and writable, and empty unless ``overwrite`` is given, in which
  case the files crackkit writes (:data:`OUTPUT_FILES`, the VTU files in
  ``fields/``, and the same inside run subfolders: compare's per-criterion
  and sweep's per-job folders) are removed first; other files are left alone.
* :func:`stop_reason` is the one-line reason a run stopped on an exception
  (``"interrupted"`` for Ctrl-C).
* :func:`write_summary` writes ``summary.json`` with ``last_step``, the
  ``step`` of the last row in ``history.csv``; every analysis writes its
  summary this way however it ends, and :func:`summary_on_stop` writes a
  minimal one when an analysis stopped before it could write its own.
"""
from __future__ import annotations

import csv
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from .._version import __version__
from ..errors import OutputFolderError
from .jsonio import dump_json

__all__ = ["OUTPUT_FILES", "check_out", "clear_outputs", "stop_reason", "write_summary", "summary_on_stop"]

#: Files crackkit writes at the top of a run, compare or sweep folder (removed by ``overwrite``).
OUTPUT_FILES = (
    "history.csv", "path.csv", "summary.json", "fields.vtu.series", "field.vtu",
    "path.png", "sif_angles.png", "force_displacement.png", "energy.png", "force_penetration.png",
    "deflection_penetration.png", "compare.csv", "compare.json", "compare_paths.png",
    "sweep.csv", "sweep.json", "sweep_paths.png", "sweep_force_displacement.png", "sweep_plot_error.txt", "fig2.png",
    "compare_force_deflection.png",
    "bench.csv", "bench.json", "report.md", "report.html", "bench_kink.png", "bench_inclined.png",
)
#: Files of the ``fields/`` subfolder (VTU series of growth, cohesive and contact runs).
FIELD_FILES = ("step_*.vtu", "contact_*.vtu")
#: A subfolder holding one of these is a run folder of a compare or sweep (cleared the same way).
RUN_MARKERS = ("summary.json", "history.csv", "fields.vtu.series", "compare.csv", "sweep.csv")


def check_out(out: str | Path, *, overwrite: bool = False, key: str = "out") -> Path:
    """Check that ``out`` can take a run's files, before any work starts.

    The folder may not exist yet (it is created and removed again to find
    out whether it can be: nothing is left behind when a later check fails);
    an existing one must be a writable folder, and empty unless
    ``overwrite``, in which case crackkit's files in it are removed
    (:func:`clear_outputs`).

    Parameters
    ----------
    out : str or Path
        The output folder.
    overwrite : bool
        Accept a non-empty folder and remove the files crackkit writes there.
    key : str
        How the user named the folder, for the message (``"--out"``, ``"out"``).

    Returns
    -------
    Path
        ``out`` as a path.

    Raises
    ------
    OutputFolderError
        Naming the folder and why it cannot be used.
    """
    folder = Path(out)
    flag = "--overwrite" if key.startswith("--") else "overwrite=True"
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(key, out, "exists and is not a folder; choose a folder")
    created: list[Path] = []
    if not folder.exists():
        missing = [p for p in (folder, *folder.parents) if not p.exists()]
        try:
            for p in reversed(missing):
                p.mkdir()
                created.append(p)
        except OSError as exc:
            _remove_dirs(created)
            raise OutputFolderError(key, out, f"cannot create the folder ({_why(exc)})") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".crackkit-probe-", dir=folder)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        _remove_dirs(created)
        raise OutputFolderError(key, out, f"cannot write in the folder ({_why(exc)})") from None
    if created:
        _remove_dirs(created)  # the writers create it when the work starts
        return folder
    entries = sorted(p.name for p in folder.iterdir())
    if entries and not overwrite:
        shown = ", ".join(entries[:3]) + (", ..." if len(entries) > 3 else "")
        raise OutputFolderError(key, out, f"the folder is not empty ({len(entries)} "
                                f"{'entry' if len(entries) == 1 else 'entries'}: {shown}); pass "
                                f"{flag} to replace crackkit's files in it, or choose another folder")
    if entries:
        try:
            clear_outputs(folder)
        except OSError as exc:
            raise OutputFolderError(key, out, f"cannot remove the files of the earlier run ({_why(exc)})") from None
    return folder


def clear_outputs(folder: Path) -> list[Path]:
    """Remove the files crackkit writes from ``folder``; other files stay.

    Removed: :data:`OUTPUT_FILES`, :data:`FIELD_FILES` in ``fields/``, and
    the same in every subfolder holding a :data:`RUN_MARKERS` file (the
    per-criterion folders of compare, the per-job folders of sweep),
    recursively; folders left empty by the removal are removed too. Symbolic
    links are never followed.

    Returns
    -------
    list of Path
        What was removed.
    """
    removed: list[Path] = []
    for name in OUTPUT_FILES:
        p = folder / name
        if p.is_file() or p.is_symlink():
            p.unlink()
            removed.append(p)
    fields = folder / "fields"
    if fields.is_dir() and not fields.is_symlink():
        for pattern in FIELD_FILES:
            for p in sorted(fields.glob(pattern)):
                if p.is_file() or p.is_symlink():
                    p.unlink()
                    removed.append(p)
        _rmdir_if_emptied(fields, removed)
    for sub in sorted(folder.iterdir()):
        if sub.is_dir() and not sub.is_symlink() and any((sub / m).exists() for m in RUN_MARKERS):
            removed += clear_outputs(sub)
            _rmdir_if_emptied(sub, removed)
    return removed


def stop_reason(exc: BaseException, where: str) -> str:
    """The one-line ``stop_reason`` of a run that stopped on ``exc``.

    Parameters
    ----------
    exc : BaseException
        What stopped the run.
    where : str
        Where it stopped, e.g. ``"step 3"``.

    Returns
    -------
    str
        ``"interrupted"`` for Ctrl-C (:class:`KeyboardInterrupt`), else
        ``"failed at <where>: <type>: <message>"`` on one line.
    """
    if isinstance(exc, KeyboardInterrupt):
        return "interrupted"
    return f"failed at {where}: {type(exc).__name__}: {one_line(exc)}"


def one_line(exc: BaseException) -> str:
    """The message of ``exc`` on one line (whitespace runs collapsed)."""
    return " ".join(str(exc).split())


def write_summary(out: str | Path, summary: dict) -> dict:
    """Write ``summary`` to ``out/summary.json``, with ``last_step`` and ``out`` added.

    ``last_step`` is the ``step`` of the last row of ``out/history.csv``
    (the last complete step of the files; None without rows).

    Returns
    -------
    dict
        The summary as written.
    """
    folder = Path(out)
    summary = {**summary, "out": str(folder), "last_step": last_step(folder)}
    (folder / "summary.json").write_text(dump_json(summary))
    return summary


def last_step(folder: Path) -> int | None:
    """The ``step`` of the last row of ``folder/history.csv`` (None if there is none)."""
    path = folder / "history.csv"
    if not path.is_file():
        return None
    last = None
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            last = row.get("step", last)
    try:
        return None if last in (None, "") else int(float(last))
    except ValueError:
        return None


@contextmanager
def summary_on_stop(out: str | Path | None, problem: Any) -> Iterator[None]:
    """Write a minimal ``summary.json`` when the body stops on an exception before the analysis wrote one.

    The net under every analysis (a plug-in's too): it catches nothing, it
    only leaves the files saying why and where the run stopped, then
    re-raises.
    """
    try:
        yield
    except BaseException as exc:
        folder = None if out is None else Path(out)
        if folder is not None and folder.is_dir() and not (folder / "summary.json").exists():
            done = last_step(folder)
            try:
                write_summary(folder, {"problem": getattr(problem, "name", str(problem)),
                                       "parameters": dict(getattr(problem, "params", {}) or {}),
                                       "stop_reason": stop_reason(exc, "the start" if done is None
                                                                  else f"the step after {done}"),
                                       "crackkit_version": __version__})
            except OSError:  # the run's own error matters more
                pass
        raise


def _why(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def _remove_dirs(created: list[Path]) -> None:
    for p in reversed(created):
        try:
            p.rmdir()
        except OSError:
            pass


def _rmdir_if_emptied(folder: Path, removed: list[Path]) -> None:
    if any(p.parent == folder for p in removed) and not any(folder.iterdir()):
        folder.rmdir()
        removed.append(folder)
