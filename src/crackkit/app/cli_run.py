"""``crackkit run``, ``crackkit compare`` and ``crackkit sweep``."""
from __future__ import annotations

import sys
import time

from .config import load_config, parse_set
from .api import build_problem, compare, default_out
from ..errors import OutputFolderError, ParameterError
from ..io.jsonio import dump_json
from ..validate import boolean
from ..io.runfiles import check_out, summary_on_stop
from ..analyses.base import analysis_for
from ..analyses.lefm_growth import GrowthOptions
from ..fracture.kink_control import KINK_CONTROLS
from .sweep import sweep


class ProgressBar:
    """Progress on stderr: a bar redrawn in place on a terminal, one plain line per step otherwise.

    Parameters
    ----------
    label : str
        What is running (the problem's name).
    stream : file-like, optional
        Default ``sys.stderr``.
    width : int
        Characters of the bar.

    Notes
    -----
    When the stream is not a terminal (a log file, a pipe) no bar characters or
    carriage returns are written: each new step is one line
    ``label: step k/n, t s, message`` (repeated calls for the same step are not
    repeated in the log).
    """

    def __init__(self, label: str, stream=None, width: int = 28):
        self.label = label
        self.stream = stream or sys.stderr
        self.width = width
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._last: int | None = None

    def __call__(self, step: int, total: int, message: str = "") -> None:
        elapsed = time.perf_counter() - self.t0
        if self.tty:
            frac = 1.0 if total <= 0 else min(1.0, step / total)
            bar = "#" * int(round(frac * self.width))
            text = f"{self.label} [{bar:<{self.width}}] step {step}/{total} {elapsed:6.1f} s {message}"
            self.stream.write("\r" + text[:160].ljust(160))
            if step >= total:
                self.stream.write("\n")
        else:
            if step == self._last:
                return
            self.stream.write(f"{self.label}: step {step}/{total}, {elapsed:.1f} s {message}".rstrip() + "\n")
        self._last = step
        self.stream.flush()


def steps_text(summary: dict) -> str:
    """``"10 growth steps, 11 states"`` (LEFM growth), or ``"40 steps"`` for analyses without states.

    Parameters
    ----------
    summary : dict
        A run's summary: ``steps`` and, for growth runs, ``states``.
    """
    steps = summary.get("steps", "?")
    states = summary.get("states")
    if states is None:
        return f"{steps} steps"
    return f"{steps} growth step{'' if steps == 1 else 's'}, {states} state{'' if states == 1 else 's'}"


def _options(args, cfg: dict) -> dict:
    """Merge config and flags (flags win) into keyword arguments of :func:`crackkit.api.run`."""
    kw = {}
    for key in ("criterion", "da", "da_relative", "adaptive", "corrector", "kink_control", "steps", "max_length",
                "solver", "sif_method", "sif_radius", "fields"):
        if key in cfg:
            kw[key] = cfg[key]
    crits = cfg.get("criteria")
    if isinstance(crits, str):
        crits = [c for c in crits.split(",") if c]
    if crits is not None:
        if not isinstance(crits, list):
            raise ParameterError("criteria", crits, "a list of criterion names")
        kw["criteria"] = tuple(crits)
    cp = dict(cfg.get("criterion_parameters", {}))
    if getattr(args, "criterion", None):
        kw["criterion"] = args.criterion
    if getattr(args, "criteria", None):
        kw["criteria"] = tuple(c for c in args.criteria.split(",") if c)
    for flag in ("da", "steps", "solver", "kink_control"):
        v = getattr(args, flag, None)
        if v is not None:
            kw[flag] = v
    if getattr(args, "corrector", False):
        kw["corrector"] = True
    if getattr(args, "adaptive", False):
        kw["adaptive"] = True
    if getattr(args, "no_fields", False):
        kw["fields"] = False
    for k, v in parse_set(getattr(args, "criterion_set", None)).items():
        cp[k] = float(v) if _is_number(v) else v
    kw["criterion_parameters"] = cp
    return kw


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def _overwrite(args, cfg: dict) -> bool:
    """``--overwrite``, or ``overwrite = true`` in the config file."""
    return bool(getattr(args, "overwrite", False)) or boolean("overwrite", cfg.get("overwrite", False))


def _out_checked(args, cfg: dict, out: str) -> bool:
    """Check the output folder before any work starts (:func:`crackkit.io.runfiles.check_out`); the overwrite flag."""
    overwrite = _overwrite(args, cfg)
    check_out(out, overwrite=overwrite, key="--out" if args.out else "out")
    return overwrite


def cmd_run(args) -> int:
    cfg = load_config(args.config)
    name, problem = build_problem(args.problem, cfg, parse_set(args.set))
    kw = _options(args, cfg)
    out = args.out or cfg.get("out") or str(default_out(name))

    kind = getattr(problem, "analysis", "lefm-growth")  # a plug-in's object may not say: LEFM
    checker = analysis_for(kind)
    checker.check_problem(problem)  # one line naming what the problem must define, before out is touched
    analysis = checker.run
    if kind == "lefm-growth":
        # validate everything before any work starts

        GrowthOptions(**{k: v for k, v in kw.items() if k in GrowthOptions.__dataclass_fields__}).checked()
        kw["overwrite"] = _out_checked(args, cfg, out)  # api.run checks again: the same answer
    else:
        _out_checked(args, cfg, out)
    bar = None if args.quiet else ProgressBar(name)
    with summary_on_stop(out, problem):
        res = analysis(problem, out=out, progress=bar, **kw)
    summary = res.summary()
    summary["out"] = out
    if args.json:
        print(dump_json(summary))
    else:
        print(f"{name}: {steps_text(summary)}, stopped: {summary.get('stop_reason', '')}; files in {out}")
    return 0


def cmd_compare(args) -> int:
    cfg = load_config(args.config)
    name, problem = build_problem(args.problem, cfg, parse_set(args.set))
    kw = _options(args, cfg)
    crits = list(kw.pop("criteria", ()) or ("mts", "msed", "merr"))
    kw.pop("criterion", None)

    for c in crits:
        GrowthOptions(criterion=c, **{k: v for k, v in kw.items() if k in GrowthOptions.__dataclass_fields__}).checked()
    out = args.out or cfg.get("out") or str(default_out(f"{name}-compare"))
    overwrite = _out_checked(args, cfg, out)
    workers = args.workers or cfg.get("workers")
    bar = None if args.quiet else ProgressBar(f"{name} compare")
    results = compare(name, crits, workers=workers, out=out, overwrite=overwrite, parameters=dict(problem.params),
                      plots=True, scheduler=args.scheduler, address=args.address, progress=bar, **kw)
    table = [{"criterion": r["criterion"], "steps": r["summary"]["steps"], "states": r["summary"].get("states"),
              "stop_reason": r["summary"]["stop_reason"],
              "tip": r["paths"][0][-1] if r["paths"] else None} for r in results]
    if args.json:
        print(dump_json({"problem": name, "out": out, "runs": table}))
    else:
        for t in table:
            print(f"{t['criterion']:>8}: {steps_text(t)}, tip {t['tip']}, {t['stop_reason']}")
        print(f"files in {out}")
    return 0


def parse_vary(items) -> dict:
    """``["beta_deg=30,45", "a=0.1"]`` -> ``{"beta_deg": ["30", "45"], "a": ["0.1"]}`` (order kept)."""
    out: dict = {}
    for item in items or []:
        if "=" not in item:
            raise ParameterError("vary", item, "KEY=V1,V2,... (comma-separated values)")
        key, vals = item.split("=", 1)
        values = [v.strip() for v in vals.split(",") if v.strip()]
        if not key.strip() or not values:
            raise ParameterError("vary", item, "KEY=V1,V2,... with a key and at least one value")
        out[key.strip()] = values
    return out


def cmd_sweep(args) -> int:
    cfg = load_config(args.config)
    name = args.problem or cfg.get("problem")
    if not name:
        raise ParameterError("problem", None, "a problem name (argument or 'problem' in the config)")
    vary = {**{k: [str(x) for x in v] for k, v in dict(cfg.get("vary", {})).items()}, **parse_vary(args.vary)}
    if not vary and not args.criteria and not cfg.get("criteria"):
        raise ParameterError("vary", None, "at least one --vary KEY=V1,V2 (or --criteria a,b)")
    kw = _options(args, cfg)
    crits = list(kw.pop("criteria", ()) or ())
    kw.pop("criterion", None)
    params = {**cfg.get("parameters", {}), **parse_set(args.set)}
    out = args.out or cfg.get("out") or str(default_out(f"{name}-sweep"))
    overwrite = _overwrite(args, cfg)
    bar = None if args.quiet else ProgressBar(f"{name} sweep")
    try:
        res = sweep(name, vary, criteria=crits, parameters=params, out=out, overwrite=overwrite,
                    workers=args.workers or cfg.get("workers"), scheduler=args.scheduler, address=args.address,
                    progress=bar, **kw)
    except OutputFolderError as exc:  # checked by sweep() once the grid is valid: name the flag
        if exc.key == "out" and args.out:
            raise OutputFolderError("--out", exc.value, exc.reason) from None
        raise
    table = res.table()
    if args.json:
        print(dump_json({"problem": name, "out": out, "wall_time": res.wall_time, "jobs": table}))
    else:
        for r in table:
            print(f"{r['job']:>32}: {r['status']}, {str(r.get('stop_reason', ''))[:70]}")
        print(f"{len(table) - len(res.failed)}/{len(table)} jobs done in {res.wall_time:.1f} s; files in {out}")
    return 1 if res.failed else 0


def add_run_commands(sub) -> None:
    for cmd, func, hlp in (("run", cmd_run, "grow the crack(s) of a problem"),
                           ("compare", cmd_compare, "run a problem once per criterion, in parallel"),
                           ("sweep", cmd_sweep, "run a problem over a grid of parameter values (x criteria), "
                                                "in parallel")):
        sp = sub.add_parser(cmd, help=hlp, description=hlp[0].upper() + hlp[1:] + ".")
        sp.add_argument("problem", nargs="?", help="problem name (default: 'problem' of the config file)")
        if cmd == "run":
            sp.add_argument("--criterion", help="criterion that drives the growth (default: the config's, else "
                                                "mts for LEFM growth, msed for cohesive insertion)")
        sp.add_argument("--criteria", help="comma-separated criteria " + (
            "evaluated for the record besides the driving one (default: none)" if cmd == "run" else
            "(default: the config's, else " + ("mts,msed,merr)" if cmd == "compare" else "none)")))
        sp.add_argument("--da", type=float, help="crack increment, a length (default: the config's, else a tenth "
                                                 "of the shortest initial crack, at most 2%% of the specimen "
                                                 "size; cohesive insertion: the problem's da)")
        sp.add_argument("--steps", type=int, help="maximum number of growth steps (default: the config's, else 10 "
                                                  "for LEFM growth, the problem's own count otherwise)")
        sp.add_argument("--corrector", action="store_true", help="predictor-corrector kink")
        sp.add_argument("--adaptive", action="store_true", help="smaller steps where the path turns")
        sp.add_argument("--kink-control", choices=KINK_CONTROLS,
                        help="cohesive insertion: lay the criterion's kink, or the root of the secant on local "
                             "symmetry through the tip's last two onsets (default: the problem's, else criterion)")
        sp.add_argument("--set", action="append", metavar="KEY=VALUE",
                        help="a problem parameter, repeatable (default: the problem's defaults; see "
                             "'crackkit show PROBLEM')")
        sp.add_argument("--criterion-set", action="append", metavar="KEY=VALUE",
                        help="a criterion parameter, repeatable (default: the criterion's defaults; see "
                             "'crackkit show CRITERION')")
        sp.add_argument("--config", help="TOML config file; flags override it (default: none)")
        sp.add_argument("--out", help="output folder (default: the config's, else a new folder named after the "
                                      "problem and the time)")
        sp.add_argument("--overwrite", action="store_true",
                        help="reuse a non-empty --out folder: remove the files crackkit wrote there first")
        sp.add_argument("--solver", help="linear solver: auto, superlu or pardiso (default: the config's, else auto)")
        sp.add_argument("--no-fields", action="store_true", help="do not write VTU fields")
        sp.add_argument("--json", action="store_true", help="print the summary as JSON instead of text")
        sp.add_argument("--quiet", action="store_true", help="no progress output on stderr")
        if cmd == "sweep":
            sp.add_argument("--vary", action="append", metavar="KEY=V1,V2,...",
                            help="a problem parameter and its values, repeat for a grid (default: the config's "
                                 "vary table)")
        if cmd in ("compare", "sweep"):
            sp.add_argument("--workers", type=int, help="parallel processes (default: the config's, else the "
                                                        "number of cores)")
            sp.add_argument("--scheduler", choices=("process", "dask", "serial"), default="process",
                            help="local process pool, a Dask cluster, or in this process")
            sp.add_argument("--address", help="Dask scheduler address (default: a local cluster)")
        sp.set_defaults(func=func)
