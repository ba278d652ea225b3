"""The one writer of a run's files: history.csv, path.csv, the VTU series, plots, summary.json.

Every analysis feeds it with its own columns and fields::

    writer = RunWriter.open(out, fields=True, plots=True)
    writer.row({"step": 0, "force": 1.0})            # history.csv, flushed as it comes
    writer.path(cracks)                               # path.csv
    writer.field_step(0, points, cells, point_data={"displacement": u})
    writer.plot("force", lambda folder: ...)          # a plot that never loses the run
    writer.finish(result.summary())                   # summary.json, then the plots

Rows are appended and flushed as each step ends, so a run that fails
part-way keeps what it had written; ``summary.json`` (written by
:func:`crackkit.io.runfiles.write_summary`) then says where it stopped. With
``out=None`` the writer records nothing and every call is a no-op, so an
analysis needs no ``if writer is not None``.
"""
from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any, Callable, Iterable, Mapping, Sequence

import numpy as np

from .runfiles import write_summary

__all__ = ["RunWriter", "write_path", "fmt", "von_mises"]


class RunWriter:
    """Writes a run's files into ``out`` (nothing when ``out`` is None).

    Parameters
    ----------
    out : str or Path or None
        Output folder (created); None: write nothing.
    fields : bool
        Write the VTU fields (:meth:`field_step`, :meth:`field_file`).
    plots : bool
        Run the plots given to :meth:`plot` at :meth:`finish`.
    columns : sequence of str, optional
        The columns of ``history.csv``; default the keys of the first row.
    digits : int, optional
        Significant digits of floats in ``history.csv``; default all
        (``repr``, round-trip).
    """

    def __init__(self, out: str | Path | None, *, fields: bool = True, plots: bool = True,
                 columns: Sequence[str] | None = None, digits: int | None = None):
        self.out = None if out is None else Path(out)
        if self.out is not None:
            self.out.mkdir(parents=True, exist_ok=True)
        #: whether fields are written (False without ``out``): compute them only then
        self.fields = bool(fields) and self.out is not None
        self.plots = bool(plots) and self.out is not None
        self.columns: list[str] | None = None if columns is None else list(columns)
        self.digits = digits
        self.plot_errors: dict[str, str] = {}
        self._csv: Any = None
        self._writer: csv.DictWriter | None = None
        self._series: list[dict] = []
        self._plots: list[tuple[str, Callable[[Path], Any]]] = []

    @classmethod
    def open(cls, out: str | Path | None, *, fields: bool = True, plots: bool = True,
             columns: Sequence[str] | None = None, digits: int | None = None) -> "RunWriter":
        """A writer for ``out`` (see the class); ``out=None`` gives one that writes nothing."""
        return cls(out, fields=fields, plots=plots, columns=columns, digits=digits)

    # -- per step -------------------------------------------------------------
    def row(self, row: Mapping[str, Any]) -> None:
        """Append one row to ``history.csv`` and flush it (columns: declared, or the first row's keys)."""
        if self.out is None:
            return
        if self._writer is None:
            if self.columns is None:
                self.columns = list(row)
            self._csv = open(self.out / "history.csv", "w", newline="")
            self._writer = csv.DictWriter(self._csv, fieldnames=self.columns, extrasaction="ignore")
            self._writer.writeheader()
        self._writer.writerow({k: fmt(row.get(k), self.digits) for k in self.columns})
        self._csv.flush()

    def rows(self, rows: Iterable[Mapping[str, Any]]) -> None:
        """:meth:`row` for each of ``rows``."""
        for r in rows:
            self.row(r)

    def path(self, cracks: Sequence[Any]) -> None:
        """(Re)write ``path.csv`` with the crack paths (objects with ``points`` and ``tip_ends``)."""
        if self.out is not None:
            write_path(self.out / "path.csv", cracks)

    def field_file(self, name: str, points: np.ndarray, cells: list, *, point_data: dict | None = None,
                   cell_data: dict | None = None) -> Path | None:
        """Write one VTU file ``out/name`` through meshio (not with ``fields=False``).

        Parameters
        ----------
        name : str
            Path inside ``out`` (``"field.vtu"``, ``"fields/contact_0003.vtu"``).
        points : ndarray
            ``(n, 2)`` or ``(n, 3)`` vertex coordinates.
        cells : list
            meshio cell blocks, ``[("triangle", (nt, 3) array), ...]``.
        point_data, cell_data : dict, optional
            meshio data; ``(n, 2)`` point vectors are padded to 3 components.

        Returns
        -------
        Path or None
            The file written, None when fields are off.
        """
        if not self.fields:
            return None
        import meshio  # deferred: import cost (~0.3 s, and runs without fields never need it)

        path = self.out / name
        path.parent.mkdir(parents=True, exist_ok=True)
        pd = {k: _pad3(np.asarray(v)) for k, v in (point_data or {}).items()}
        meshio.write(path, meshio.Mesh(_pad3(np.asarray(points, float)), cells, point_data=pd,
                                       cell_data=cell_data or {}))
        return path

    def field_step(self, step: int, points: np.ndarray, cells: list, *, point_data: dict | None = None,
                   cell_data: dict | None = None, time: float | None = None) -> None:
        """``fields/step_NNNN.vtu`` and its entry in ``fields.vtu.series`` (``time`` default ``step``)."""
        name = f"fields/step_{step:04d}.vtu"
        if self.field_file(name, points, cells, point_data=point_data, cell_data=cell_data) is None:
            return
        self._series.append({"name": name, "time": step if time is None else time})
        (self.out / "fields.vtu.series").write_text(
            json.dumps({"file-series-version": "1.0", "files": self._series}, indent=1))

    def plot(self, name: str, fn: Callable[[Path], Any]) -> None:
        """Plot ``fn(out)`` at :meth:`finish`; a failing plot is recorded (``plot_error``), never raised."""
        if self.plots:
            self._plots.append((name, fn))

    # -- end ------------------------------------------------------------------
    def close(self) -> None:
        """Close ``history.csv`` (done by :meth:`finish`)."""
        if self._csv is not None:
            self._csv.close()
            self._csv = None

    def finish(self, summary: dict) -> dict:
        """Close the history, write ``summary.json`` (on every stop), then run the plots.

        Plots run after the summary is on disk; the messages of those that
        fail go to ``plot_error`` in ``summary.json`` (plots are a
        convenience: they never lose the run).

        Returns
        -------
        dict
            The summary as written (with ``out`` and ``last_step``); ``summary`` unchanged without ``out``.
        """
        self.close()
        if self.out is None:
            return summary
        written = write_summary(self.out, summary)
        plots, self._plots = self._plots, []
        for name, fn in plots:
            try:
                fn(self.out)
            except Exception as exc:  # plots are a convenience; never lose the run for them
                self.plot_errors[name] = str(exc)
        if self.plot_errors:
            written = write_summary(self.out, {**written, "plot_error": "; ".join(self.plot_errors.values())})
        return written


def _pad3(a: np.ndarray) -> np.ndarray:
    """``(n, 2)`` -> ``(n, 3)`` with a zero third column; anything else unchanged."""
    if a.ndim == 2 and a.shape[1] == 2:
        return np.c_[a, np.zeros(a.shape[0])]
    return a


def fmt(v: Any, digits: int | None = None) -> Any:
    """A history.csv cell: floats round-trip (``repr``) or with ``digits`` significant digits."""
    if isinstance(v, (float, np.floating)):
        return repr(float(v)) if digits is None else f"{float(v):.{digits}g}"
    return v


def von_mises(s: np.ndarray, material: Any) -> np.ndarray:
    """Von Mises stress of the in-plane stress ``s = (sxx, syy, sxy)`` (plane strain: ``szz = nu (sxx + syy)``)."""
    sxx, syy, sxy = s
    szz = material.nu * (sxx + syy) if getattr(material, "plane", "strain") == "strain" else 0 * sxx
    return np.sqrt(0.5 * ((sxx - syy) ** 2 + (syy - szz) ** 2 + (szz - sxx) ** 2) + 3 * sxy**2)


def write_path(path: Path, cracks: Sequence[Any]) -> None:
    """``path.csv``: crack, vertex index, x, y, and whether the vertex is a tip."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["crack", "index", "x", "y", "tip"])
        for ci, c in enumerate(cracks):
            n = len(c.points)
            ends = {0 if e == 0 else n - 1 for e in c.tip_ends}
            for k, (x, y) in enumerate(c.points):
                w.writerow([ci, k, repr(float(x)), repr(float(y)), int(k in ends)])
