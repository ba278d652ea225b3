"""Contact benchmarks: Newton cost with and without contact, Hertz profiles, patch test NTS vs STS.

Run ``python benchmarks/bench_contact.py [--fine]``; writes
``benchmarks/results/contact.json`` and PNG plots next to it:

* ``contact_hertz_profile.png`` -- nominal pressure of the FE solution against
  ``p0 sqrt(1 - x^2/a^2)`` (rigid plane and elastic half-space);
* ``contact_patch.png`` -- contact pressure across non-matching meshes, segment-
  to-segment (mortar segmentation) against node-to-segment.

Cost: for the sliding block and the Hertz cylinder, Newton iterations per step
and time per iteration (split into body assembly, contact search + residual +
tangent, and linear solve), against the same mesh without contact (block on
rollers, cylinder with its contact facets fixed), which is linear: one
iteration per step.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE.parent / "tests"))


class Timer:
    """Accumulates the time spent in the model's three parts during a run."""

    def __init__(self):
        self.t = {"bodies": 0.0, "contact": 0.0, "solve": 0.0}
        self.n = {"bodies": 0, "contact": 0, "solve": 0}

    def install(self):
        import crackkit.contact.bodies as B
        import crackkit.contact.solver as S
        import crackkit.linalg as L

        self._orig = (B.MultiBody.assemble, S.assemble_pairs, L.factorize)
        timer = self

        def wrap(fn, key):
            def inner(*a, **k):
                t0 = time.perf_counter()
                try:
                    return fn(*a, **k)
                finally:
                    timer.t[key] += time.perf_counter() - t0
                    timer.n[key] += 1
            return inner

        B.MultiBody.assemble = wrap(self._orig[0], "bodies")
        S.assemble_pairs = wrap(self._orig[1], "contact")
        fac = self._orig[2]

        def factorize(*a, **k):
            t0 = time.perf_counter()
            f = fac(*a, **k)
            solve = f.solve

            def timed(b):
                t1 = time.perf_counter()
                try:
                    return solve(b)
                finally:
                    timer.t["solve"] += time.perf_counter() - t1
            f.solve = timed
            timer.t["solve"] += time.perf_counter() - t0
            timer.n["solve"] += 1
            return f

        # every module that imported the name (crackkit.linalg, crackkit.nonlinear.factor, ...)
        self._users = [m for name, m in list(sys.modules.items())
                       if name.startswith("crackkit") and getattr(m, "factorize", None) is fac]
        for m in self._users:
            m.factorize = factorize
        return self

    def remove(self):
        import crackkit.contact.bodies as B
        import crackkit.contact.solver as S

        B.MultiBody.assemble, S.assemble_pairs = self._orig[:2]
        for m in self._users:
            m.factorize = self._orig[2]


def run_timed(model, **kw):
    from crackkit.contact import solve

    tm = Timer().install()
    t0 = time.perf_counter()
    try:
        res = solve(model, **kw)
    finally:
        tm.remove()
    wall = time.perf_counter() - t0
    its = [s.iterations for s in res.steps]
    n_it = max(tm.n["solve"], 1)
    return {"dofs": model.mb.ndofs, "steps": len(res.steps), "cutbacks": res.cutbacks,
            "iterations_per_step": float(np.mean(its)), "max_iterations": int(max(its)),
            "wall_s": wall, "factorisations": tm.n["solve"], "time_per_iteration_s": wall / n_it,
            "per_iteration_s": {k: v / n_it for k, v in tm.t.items()},
            "max_energy_error": max(s.energy_error for s in res.steps)}, res


def bench_block():
    from crackkit.contact import Body, ContactModel, Fix, Load
    from crackkit.problems.sliding_block import SlidingBlock

    pb = SlidingBlock(nx=40, ny=20)
    st = pb.contact_setup()
    with_contact, _ = run_timed(ContactModel(st.bodies, st.pairs, st.rigid), t_end=st.t_end, steps=st.steps)
    q = pb.normal_load / pb.W
    b = Body("block", pb.mesh(), pb.material(),
             [Load("top", (0.0, -q)), Fix("top", ux=lambda t: pb.slip * min(max(t - 1, 0), 1)),
              Fix("bottom", uy=0.0)])
    without, _ = run_timed(ContactModel([b], []), t_end=st.t_end, steps=st.steps, event_fraction=None)
    return {"case": "sliding block 40x20 P2, mu=0.3", "contact": with_contact, "no_contact": without}


def bench_hertz(h_contact):
    from crackkit.contact import Body, ContactModel, Fix, Load
    from crackkit.contact.bodies import curved_mesh
    from crackkit.problems.hertz import Hertz

    pb = Hertz(h_contact=h_contact, steps=4)
    st = pb.contact_setup()
    model = ContactModel(st.bodies, st.pairs, st.rigid)
    with_contact, res = run_timed(model, t_end=st.t_end, steps=st.steps)
    summ = res.summary()
    summ.update(pb.contact_summary(res))
    # same mesh, no contact: the facets of the converged contact zone fixed in y
    a = pb.reference()["hertz_half_width"]
    mesh = curved_mesh(pb._mesh(pb.domain()), {"surface": ((0.0, pb.R), pb.R)})
    b = Body("cylinder", mesh, pb.material(),
             [Fix("axis", ux=0.0), Load("top", (0.0, -0.5 * pb.load / pb.R)),
              Fix(lambda x: (x[1] < 1e-9 + x[0] ** 2) & (x[0] < a), uy=0.0)])
    without, _ = run_timed(ContactModel([b], []), t_end=1.0, steps=st.steps)
    prof = pb.profile(res)
    return {"case": f"Hertz rigid plane, h_contact = a * {h_contact}", "contact": with_contact,
            "no_contact": without,
            "accuracy": {k: summ[k] for k in ("half_width_error", "peak_pressure_error", "penetration_over_h",
                                              "contact_half_width", "hertz_half_width", "peak_pressure",
                                              "hertz_peak_pressure")}}, prof, summ


def hertz_elastic(h_contact):
    from crackkit.analyses.contact import run_contact
    from crackkit.problems.hertz import Hertz

    pb = Hertz(rigid=False, h_contact=h_contact, steps=4)
    res = run_contact(pb)
    s = res.summary()
    return pb.profile(res), {k: s[k] for k in ("half_width_error", "peak_pressure_error", "penetration_over_h",
                                               "contact_half_width", "hertz_half_width", "peak_pressure",
                                               "hertz_peak_pressure", "max_energy_error", "mean_iterations")}


def patch_profiles():
    from test_contact_patch import patch

    out = {}
    for scheme in ("sts", "nts"):
        err, pts, _ = patch(scheme, "P2", "lower")
        o = np.argsort(pts.x[:, 0])
        out[scheme] = {"x": pts.x[o, 0].tolist(), "p_over_p0": (1 + err[o]).tolist(),
                       "max_deviation": float(np.abs(err).max())}
    return out


def plot(hertz_rigid, hertz_el, patch, folder):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, (prof, s, title) in zip(axes, ((hertz_rigid[0], hertz_rigid[1], "rigid plane"),
                                           (hertz_el[0], hertz_el[1], "elastic half-space"))):
        a, p0 = s["hertz_half_width"], s["hertz_peak_pressure"]
        xx = np.linspace(0, 1.0, 200)
        ax.plot(xx, np.sqrt(1 - xx**2), "k-", label=r"Hertz $p_0\sqrt{1-x^2/a^2}$")
        ax.plot(prof["x"] / a, prof["p"] / p0, "o", ms=3, label="crackkit (Gauss points)")
        ax.set_xlim(0, 1.4)
        ax.set_xlabel("x / a")
        ax.set_ylabel("p / p0")
        ax.set_title(f"Hertz, {title}: a {100 * s['half_width_error']:+.2f} %, "
                     f"p0 {100 * s['peak_pressure_error']:+.2f} %", fontsize=9)
        ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "contact_hertz_profile.png", dpi=120)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(6, 3.6))
    for scheme, style in (("sts", "o-"), ("nts", "s--")):
        d = patch[scheme]
        ax.plot(d["x"], d["p_over_p0"], style, ms=3,
                label=f"{scheme.upper()}: max deviation {100 * d['max_deviation']:.3g} %")
    ax.axhline(1.0, color="k", lw=0.8)
    ax.set_xlabel("x")
    ax.set_ylabel("p / p0")
    ax.set_title("contact patch test, non-matching P2 meshes (7 / 11 facets)", fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(folder / "contact_patch.png", dpi=120)
    plt.close(fig)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fine", action="store_true", help="Hertz at h = a/20 as well (slower)")
    args = ap.parse_args(argv)
    from crackkit.linalg import available_backends

    available_backends()  # load PARDISO once, outside the timings
    folder = HERE / "results"
    folder.mkdir(exist_ok=True)
    out = {"block": bench_block()}
    hr, prof, summ = bench_hertz(0.1)
    out["hertz"] = [hr]
    if args.fine:
        out["hertz"].append(bench_hertz(0.05)[0])
    prof_el, s_el = hertz_elastic(0.1)
    out["hertz_elastic"] = s_el
    pp = patch_profiles()
    out["patch"] = {k: {"max_deviation": v["max_deviation"]} for k, v in pp.items()}
    plot((prof, summ), (prof_el, s_el), pp, folder)
    (folder / "contact.json").write_text(json.dumps(out, indent=1, default=float))
    print(json.dumps(out, indent=1, default=float))


if __name__ == "__main__":
    main()
