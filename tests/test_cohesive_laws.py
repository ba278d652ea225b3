"""Traction-separation laws against independent references.

References: numerical integration of the tractions along loading paths (the
fracture energy and the B-K criterion), central finite differences (tangent)
and the defining properties of secant unloading and penalty contact.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from scipy.integrate import simpson, trapezoid

from crackkit.plugin import builtin
from crackkit.cohesive import BUILTIN_LAWS, Bilinear, BilinearMixed, Exponential, Trapezoidal, check_law
from crackkit.cohesive.base import PiecewiseLinearEnvelope, UncoupledLaw
from crackkit.errors import ParameterError
from crackkit.registry import Registry

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])

pos = st.floats(0.2, 5.0)
ratio = st.floats(0.003, 0.3)  # onset opening / failure opening


@st.composite
def laws(draw, kinds=("bilinear", "exponential", "trapezoidal", "bilinear-mixed")):
    kind = draw(st.sampled_from(kinds))
    Gc, s, tau, GII = draw(pos), draw(pos), draw(pos), draw(pos)
    if kind == "bilinear":
        dc = 2 * Gc / s
        return Bilinear(Gc=Gc, sigma_max=s, tau_max=tau, Gc_II=GII, delta_0=draw(ratio) * dc,
                        K0_t=tau / (draw(ratio) * 2 * GII / tau))
    if kind == "exponential":
        return Exponential(Gc=Gc, sigma_max=s, tau_max=tau, Gc_II=GII)
    if kind == "trapezoidal":
        l1 = draw(st.floats(0.02, 0.6))
        l2 = draw(st.floats(l1 + 0.05, 0.98))
        return Trapezoidal(Gc=Gc, sigma_max=s, tau_max=tau, Gc_II=GII, lambda_1=l1, lambda_2=l2)
    K_need = max(s * s / Gc, tau * tau / GII)
    return BilinearMixed(Gc=Gc, Gc_II=GII, eta=draw(st.floats(0.8, 3.0)), sigma_max=s, tau_max=tau,
                         K0=K_need * draw(st.floats(2.0, 200.0)))


def failure_opening(law, mode):
    """An opening well past failure (asymptotic laws: where the remaining energy < 1e-20)."""
    if isinstance(law, Exponential):
        return 60.0 * (law.delta_n if mode == "n" else law.delta_t)
    return 1.05 * (law.critical_opening if mode == "n" else law.critical_sliding)


def pure_path_work(law, mode, npts=100001):
    """Numerical int t . d(delta) along a monotonic pure-mode path from 0 to failure."""
    dmax = failure_opening(law, mode)
    d = np.linspace(0.0, dmax, npts)
    # put grid points on the kinks of piecewise-linear curves (standard for the trapezoidal rule)
    env = getattr(law, "normal" if mode == "n" else "shear", None)
    kinks = getattr(env, "x", None)
    if kinks is None and hasattr(law, "onset_opening") and not isinstance(law, Exponential):
        kinks = [law.onset_opening, law.critical_opening] if mode == "n" else \
            [law.onset_sliding, law.critical_sliding]
    if kinks is not None:
        d = np.union1d(d, kinks)
    z = np.zeros_like(d)
    state = law.initial_state(d.shape)  # monotonic path: each point's own history is virgin
    if mode == "n":
        t, _, _, new = law.evaluate(d, z, state)
    else:
        _, t, _, new = law.evaluate(z, d, state)
    return simpson(t, x=d) if isinstance(law, Exponential) else trapezoid(t, d), new


def run(law, dn, dt, state=None):
    """Evaluate a path step by step, committing each step; return tractions and states."""
    state = law.initial_state(()) if state is None else state
    tn, tt, states = [], [], []
    for a, b in zip(dn, dt):
        t_n, t_t, _, state = law.evaluate(a, b, state)
        tn.append(float(t_n))
        tt.append(float(t_t))
        states.append(state)
    return np.array(tn), np.array(tt), states


# ---------------------------------------------------------------------------------
def test_builtin_registration_and_interface():
    reg = Registry("cohesive laws")
    builtin.crackkit_register_cohesive_laws(reg)
    assert reg.names() == sorted(["bilinear", "bilinear-mixed", "exponential", "trapezoidal"])
    for cls in BUILTIN_LAWS:
        check_law(cls)
        check_law(cls())
    law = reg.create("bilinear", Gc=2.0, sigma_max=4.0)
    assert law.critical_opening == pytest.approx(1.0)
    with pytest.raises(ParameterError) as err:
        reg.create("bilinear", Gc=1.0, sigmamax=1.0)
    assert err.value.key == "sigmamax"
    with pytest.raises(TypeError):
        check_law(object())


@pytest.mark.parametrize("cls, kwargs, key", [
    (Bilinear, {"Gc": -1.0}, "Gc"),
    (Bilinear, {"sigma_max": 0.0}, "sigma_max"),
    (Bilinear, {"K0": 0.1}, "K0"),  # onset beyond failure opening
    (Bilinear, {"delta_0": 3.0}, "delta_0"),
    (Bilinear, {"K0": 10.0, "delta_0": 0.1}, "delta_0"),
    (Bilinear, {"tau_max": float("nan")}, "tau_max"),
    (Bilinear, {"K0_t": 0.01}, "K0_t"),
    (Trapezoidal, {"lambda_1": 0.6, "lambda_2": 0.5}, "lambda_2"),
    (Trapezoidal, {"lambda_1": 0.0}, "lambda_1"),
    (Exponential, {"failure_ratio": 1.0}, "failure_ratio"),
    (Exponential, {"penalty": 0.0}, "penalty"),
    (BilinearMixed, {"eta": 0.0}, "eta"),
    (BilinearMixed, {"K0": 0.2}, "K0"),
    (BilinearMixed, {"Gc_II": "x"}, "Gc_II"),
])
def test_bad_parameters_name_key(cls, kwargs, key):
    with pytest.raises(ParameterError) as err:
        cls(**kwargs)
    assert err.value.key == key
    assert err.value.allowed


# ---------------------------------------------------------------------------------
@FAST
@given(laws(), st.sampled_from("nt"))
def test_area_under_pure_mode_curve_is_fracture_energy(law, mode):
    work, state = pure_path_work(law, mode)
    G = law.Gc if mode == "n" else law.Gc_II
    assert work == pytest.approx(G, rel=1e-6)
    # the closed-form dissipated energy at the end of the path agrees
    assert float(law.dissipated_energy({k: v[-1] for k, v in state.items()})) == pytest.approx(G, rel=1e-6)
    assert bool(law.is_broken({k: v[-1] for k, v in state.items()}))


def test_area_with_history_driven_path_matches():
    # the same integral, step by step through the history (not the virgin-state shortcut)
    for law in (Bilinear(Gc=1.3, sigma_max=2.0, delta_0=0.05), Trapezoidal(Gc=0.7, sigma_max=1.5),
                BilinearMixed(Gc=1.0, Gc_II=2.0, sigma_max=1.0, tau_max=1.5, K0=100.0)):
        d = np.linspace(0.0, 1.05 * law.critical_opening, 3001)
        tn, tt, states = run(law, d, np.zeros_like(d))
        assert trapezoid(tn, d) == pytest.approx(law.Gc, rel=1e-5)
        assert float(law.dissipated_energy(states[-1])) == pytest.approx(law.Gc, rel=1e-9)


def test_exponential_is_xu_needleman():
    law = Exponential(Gc=2.0, sigma_max=3.0, tau_max=1.5, Gc_II=1.0)
    dn = law.Gc / (math.e * law.sigma_max)
    assert law.delta_n == pytest.approx(dn)
    x = np.linspace(0.0, 5 * dn, 11)
    t, _ = law.traction(x, 0 * x, law.initial_state(x.shape))
    np.testing.assert_allclose(t, math.e * 3.0 * (x / dn) * np.exp(-x / dn), rtol=1e-13)
    # peak tractions are the strengths
    tpeak, _ = law.traction(dn, 0.0, law.initial_state())
    _, speak = law.traction(0.0, law.delta_t / math.sqrt(2.0), law.initial_state())
    assert float(tpeak) == pytest.approx(3.0) and float(speak) == pytest.approx(1.5)


def test_bilinear_closed_form():
    law = Bilinear(Gc=1.0, sigma_max=2.0, K0=100.0)
    assert law.onset_opening == pytest.approx(0.02)
    assert law.critical_opening == pytest.approx(1.0)
    t, _ = law.traction(np.array([0.01, 0.02, 0.51, 1.0, 2.0]), 0.0, law.initial_state(5))
    np.testing.assert_allclose(t, [1.0, 2.0, 2.0 * 0.49 / 0.98, 0.0, 0.0], atol=1e-14)


# ---------------------------------------------------------------------------------
def fd_tangent(law, dn, dt, state, h, side=0):
    """Central (side=0), forward (+1) or backward (-1) differences of the tractions."""
    D = np.zeros((2, 2))
    for j, (a, b) in enumerate(((h, 0.0), (0.0, h))):
        hp, hm = (1.0, 1.0) if side == 0 else ((1.0, 0.0) if side > 0 else (0.0, 1.0))
        tp = law.traction(dn + hp * a, dt + hp * b, state)
        tm = law.traction(dn - hm * a, dt - hm * b, state)
        D[:, j] = [(float(tp[i]) - float(tm[i])) / ((hp + hm) * h) for i in range(2)]
    return D


@FAST
@given(laws(), st.floats(-0.5, 1.2), st.floats(-1.2, 1.2), st.floats(0.0, 1.0), st.floats(-1.0, 1.0))
def test_tangent_matches_central_differences(law, an, at, pn, pt):
    # openings and a prior (possibly damaging) history as fractions of the failure openings
    sn, stt = failure_opening(law, "n"), failure_opening(law, "t")
    if isinstance(law, Exponential):
        sn, stt = sn / 10, stt / 10
    _, _, _, state = law.evaluate(pn * sn, pt * stt, law.initial_state())
    dn, dt = an * sn, at * stt
    h = 1e-7 * max(sn, stt)
    fd = fd_tangent(law, dn, dt, state, h)
    scale = law.initial_stiffness * max(1.0, law.penalty) + law.initial_stiffness_t
    # skip points on or within h of a kink (contact at delta_n = 0, the previous maximum,
    # onset, failure): there one-sided differences disagree
    fwd = fd_tangent(law, dn, dt, state, h, +1)
    bwd = fd_tangent(law, dn, dt, state, h, -1)
    assume(np.allclose(fwd, bwd, rtol=1e-3, atol=1e-5 * scale))
    _, _, D, _ = law.evaluate(dn, dt, state)
    np.testing.assert_allclose(D, fd, rtol=1e-4, atol=1e-6 * scale)


@pytest.mark.parametrize("law", [Bilinear(Gc=1.0, sigma_max=2.0, K0=50.0), Trapezoidal(),
                                 Exponential(), BilinearMixed(Gc=1.0, Gc_II=1.5, K0=40.0)])
def test_tractions_continuous_at_kinks(law):
    st0 = law.evaluate(0.3 * law.critical_opening, 0.2 * law.critical_sliding, law.initial_state())[3]
    points = [0.0, law.onset_opening, 0.3 * law.critical_opening, law.critical_opening]
    for p in points:
        for eps in (1e-9, -1e-9):
            a = np.array(law.traction(p + eps, 0.2 * law.critical_sliding, st0))
            b = np.array(law.traction(p, 0.2 * law.critical_sliding, st0))
            assert np.all(np.abs(a - b) <= 1e-6 * law.sigma_max)


# ---------------------------------------------------------------------------------
@pytest.mark.parametrize("law", [Bilinear(Gc=1.0, sigma_max=2.0, delta_0=0.1), Trapezoidal(Gc=1.0, sigma_max=1.0),
                                 Exponential(Gc=1.0, sigma_max=1.0), BilinearMixed(Gc=1.0, Gc_II=2.0, K0=30.0)])
@pytest.mark.parametrize("mode", ["n", "t", "mixed"])
def test_unloading_reloading_follows_damaged_secant(law, mode):
    e = {"n": (1.0, 0.0), "t": (0.0, 1.0), "mixed": (0.6, 0.8)}[mode]
    dmax = 0.5 * (e[0] * law.critical_opening + e[1] * law.critical_sliding)
    if isinstance(law, Exponential):
        dmax = 2.0 * (e[0] * law.delta_n + e[1] * law.delta_t)
    up = np.linspace(0.0, dmax, 50)
    down = np.linspace(dmax, 0.0, 41)[1:]
    again = np.linspace(0.0, dmax, 41)[1:]
    beyond = np.linspace(dmax, 1.2 * dmax, 11)[1:]
    s = np.concatenate([up, down, again, beyond])
    tn, tt, states = run(law, e[0] * s, e[1] * s)
    tmag = e[0] * tn + e[1] * tt  # traction along the path direction
    k = up.size - 1
    secant = tmag[k] / dmax
    assert 0 < secant < law.initial_stiffness  # damaged
    seg = slice(k, k + down.size + again.size + 1)
    np.testing.assert_allclose(tmag[seg], secant * s[seg], rtol=1e-10, atol=1e-14)
    assert abs(tmag[k + down.size]) < 1e-14  # zero traction at zero opening
    dam = np.array([float(law.damage(x)) for x in states])
    np.testing.assert_allclose(dam[seg], dam[k], rtol=1e-12)  # no damage while under the envelope
    # past the previous maximum the virgin-path envelope is followed again
    tn_vv, tt_vv, _, _ = law.evaluate(e[0] * beyond, e[1] * beyond, law.initial_state(beyond.shape))
    np.testing.assert_allclose(tn[-beyond.size:], tn_vv, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(tt[-beyond.size:], tt_vv, rtol=1e-10, atol=1e-14)
    # dissipated energy of the closed form = numerical work of a load-unload cycle
    # (fine monotonic loading, then the linear unloading just verified)
    fine = np.linspace(0.0, dmax, 200001)
    a, b, _, _ = law.evaluate(e[0] * fine, e[1] * fine, law.initial_state(fine.shape))
    w = trapezoid(e[0] * a + e[1] * b, fine) - 0.5 * tmag[k] * dmax
    assert w == pytest.approx(float(law.dissipated_energy(states[k + down.size])), rel=1e-6)


@pytest.mark.parametrize("law", [Bilinear(Gc=1.0, sigma_max=2.0, delta_0=0.1, penalty=10.0), Trapezoidal(),
                                 Exponential(), BilinearMixed(Gc=1.0, Gc_II=2.0, K0=30.0, penalty=5.0)])
def test_penalty_in_compression(law):
    K = law.penalty * law.initial_stiffness
    for pre in (0.0, 0.5, 2.0):  # virgin, damaged, broken
        st0 = law.evaluate(pre * law.critical_opening, 0.0, law.initial_state())[3]
        dn = np.array([-1e-3, -0.1, -1.0]) * law.critical_opening
        tn, tt, D, new = law.evaluate(dn, 0.0, st0)
        np.testing.assert_allclose(tn, K * dn, rtol=1e-12)
        np.testing.assert_allclose(D[0, 0], K, rtol=1e-12)
        np.testing.assert_allclose(law.damage(new), law.damage(st0))  # contact does not damage
        # shear under contact is the shear at zero opening
        tt_c = law.traction(dn, 0.1 * law.critical_sliding, st0)[1]
        tt_0 = law.traction(0.0, 0.1 * law.critical_sliding, st0)[1]
        np.testing.assert_allclose(tt_c, tt_0, rtol=1e-12)


@FAST
@given(laws(), st.lists(st.tuples(st.floats(-1.0, 1.5), st.floats(-1.5, 1.5)), min_size=2, max_size=25))
def test_damage_and_dissipation_never_decrease(law, path):
    sn, stt = law.critical_opening, law.critical_sliding
    if isinstance(law, Exponential):
        sn, stt = 5 * law.delta_n, 5 * law.delta_t
    state = law.initial_state(())
    last_d, last_w = 0.0, 0.0
    for a, b in path:
        *_, state = law.evaluate(a * sn, b * stt, state)
        d, w = float(law.damage(state)), float(law.dissipated_energy(state))
        assert 0.0 <= d <= 1.0
        assert d >= last_d - 1e-15 and w >= last_w - 1e-12 * max(law.Gc, law.Gc_II)
        assert w <= max(law.Gc, law.Gc_II) * (1 + 1e-9) + law.Gc + law.Gc_II  # bounded
        for v in state.values():
            assert np.all(np.isfinite(v))
        last_d, last_w = d, w


@FAST
@given(laws(), st.floats(-1.0, 1.5), st.floats(-1.5, 1.5))
def test_evaluate_does_not_mutate_state(law, a, b):
    shape = (3, 2)
    state = law.evaluate(np.full(shape, 0.3 * law.critical_opening), 0.0, law.initial_state(shape))[3]
    before = {k: v.copy() for k, v in state.items()}
    dn = np.full(shape, a * law.critical_opening)
    dt = np.linspace(-1, 1, 6).reshape(shape) * b * law.critical_sliding
    t_n, t_t, D, new = law.evaluate(dn, dt, state)
    assert t_n.shape == shape and t_t.shape == shape and D.shape == (2, 2) + shape
    for k in state:
        np.testing.assert_array_equal(state[k], before[k])
        assert not np.shares_memory(new[k], state[k])
        assert new[k].shape == shape


def test_uncoupled_modes_are_independent():
    law = Bilinear(Gc=1.0, sigma_max=1.0, tau_max=0.5, Gc_II=2.0, delta_0=0.05)
    # break the normal mode: shear is untouched
    st0 = law.evaluate(3.0, 0.0, law.initial_state())[3]
    assert bool(law.is_broken(st0)) and float(law.damage_t(st0)) == 0.0
    _, tt, D, _ = law.evaluate(0.0, 0.01, st0)
    assert float(tt) == pytest.approx(law.K0_t * 0.01)
    assert D[0, 1] == 0.0 and D[1, 0] == 0.0


def test_piecewise_linear_envelope_rejects_rising_secant():
    with pytest.raises(ValueError):
        PiecewiseLinearEnvelope([0.0, 1.0, 2.0, 3.0], [0.0, 1.0, 3.0, 0.0])
    env = PiecewiseLinearEnvelope([0.0, 1.0, 3.0], [0.0, 2.0, 0.0])
    assert env.G == pytest.approx(3.0) and env.work(np.array(10.0)) == pytest.approx(3.0)
    assert isinstance(Bilinear(), UncoupledLaw)


# ---------------------------------------------------------------------------------
def bk(law, m):
    return law.Gc + (law.Gc_II - law.Gc) * m**law.eta


@pytest.mark.parametrize("mode, G", [("n", "Gc"), ("t", "Gc_II")])
def test_mixed_law_pure_modes(mode, G):
    law = BilinearMixed(Gc=0.8, Gc_II=2.5, eta=1.45, sigma_max=2.0, tau_max=3.0, K0=500.0)
    work, _ = pure_path_work(law, mode)
    assert work == pytest.approx(getattr(law, G), rel=1e-6)
    # a pure mode is the (uncoupled) bilinear law with the same data
    ref = Bilinear(Gc=0.8, sigma_max=2.0, K0=500.0, tau_max=3.0, Gc_II=2.5)
    d = np.linspace(0.0, 1.0, 101)
    z = 0 * d
    dn, dt = (d, z) if mode == "n" else (z, d)
    a = law.evaluate(dn, dt, law.initial_state(d.shape))
    b = ref.evaluate(dn, dt, ref.initial_state(d.shape))
    np.testing.assert_allclose(a[0], b[0], atol=1e-12)
    np.testing.assert_allclose(a[1], b[1], atol=1e-12)


@FAST
@given(st.floats(0.2, 3.0), st.floats(0.2, 3.0), st.floats(0.5, 3.0), st.floats(0.3, 3.0), st.floats(0.3, 3.0),
       st.floats(0.0, math.pi / 2), st.floats(3.0, 100.0))
def test_mixed_law_follows_benzeggagh_kenane(GI, GII, eta, s, tau, angle, kfac):
    K0 = kfac * max(s * s / GI, tau * tau / GII, tau * tau / GI, s * s / GII)
    law = BilinearMixed(Gc=GI, Gc_II=GII, eta=eta, sigma_max=s, tau_max=tau, K0=K0)
    c, sn = math.cos(angle), math.sin(angle)
    # failure point of the path, found on the black box by bisection (traction zero beyond)
    lo, hi = 0.0, 4.0 * max(GI, GII) / min(s, tau)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        t = law.traction(c * mid, sn * mid, law.initial_state())
        lo, hi = (mid, hi) if abs(float(t[0])) + abs(float(t[1])) > 0 else (lo, mid)
    lam = np.union1d(np.linspace(0.0, 1.01 * hi, 40001), [hi])
    dn, dt = c * lam, sn * lam
    t_n, t_t, _, new = law.evaluate(dn, dt, law.initial_state(lam.shape))  # proportional, monotonic
    assert t_n[-1] == 0.0 and t_t[-1] == 0.0
    G_I = trapezoid(t_n, dn)
    G_II = trapezoid(t_t, dt)
    GT = G_I + G_II
    ratio = G_II / GT
    assert GT == pytest.approx(bk(law, ratio), rel=1e-5)
    assert float(law.dissipated_energy({k: v[-1] for k, v in new.items()})) == pytest.approx(GT, rel=1e-5)


def test_mixed_law_damage_never_heals_when_mixity_changes():
    law = BilinearMixed(Gc=1.0, Gc_II=4.0, eta=2.0, sigma_max=1.0, tau_max=1.0, K0=100.0)
    st0 = law.evaluate(0.03, 0.0, law.initial_state())[3]  # mode I, d = 2 * 0.02 / (0.03 * 1.99)
    d0 = float(law.damage(st0))
    assert d0 == pytest.approx(2 * 0.02 / (0.03 * 1.99))
    # a smaller shear sliding whose own trial damage (1/3) is below d0 and above zero
    t_n, t_t, _, st1 = law.evaluate(0.0, 0.015, st0)
    assert float(law.damage(st1)) == pytest.approx(d0)
    assert float(t_t) == pytest.approx((1 - d0) * 100.0 * 0.015)
    assert float(law.dissipated_energy(st1)) == pytest.approx(float(law.dissipated_energy(st0)))
    # beyond it, damage grows from d0 and so does the dissipated energy
    _, _, _, st2 = law.evaluate(0.0, 0.2, st1)
    assert float(law.damage(st2)) > d0
    assert float(law.dissipated_energy(st2)) > float(law.dissipated_energy(st1))


def test_documented_plugin_example_registers_and_is_a_valid_law():
    """The plug-in example of docs/cohesive.md, run through a pluggy plug-in manager."""
    import pathlib
    import re
    import types

    import pluggy

    from crackkit.plugin import hookspecs

    doc = (pathlib.Path(__file__).resolve().parents[1] / "docs" / "cohesive.md").read_text()
    code = next(b for b in re.findall(r"```python\n(.*?)```", doc, re.S) if "class Trilinear" in b)
    plugin = types.ModuleType("doc_trilinear")
    exec(compile(code, "docs/cohesive.md", "exec"), plugin.__dict__)
    pm = pluggy.PluginManager("crackkit")
    pm.add_hookspecs(hookspecs)
    pm.register(builtin, name="crackkit.builtin")
    pm.register(plugin, name="doc_trilinear")
    reg = Registry("cohesive laws")
    pm.hook.crackkit_register_cohesive_laws(registry=reg)
    assert "trilinear" in reg and "bilinear" in reg
    law = reg.create("trilinear", Gc=0.7, sigma_max=1.3, knee=0.25)
    check_law(law)
    for mode in "nt":
        work, _ = pure_path_work(law, mode)
        assert work == pytest.approx(0.7, rel=1e-6)
    st0 = law.evaluate(0.4 * law.critical_opening, 0.0, law.initial_state())[3]
    h = 1e-7 * law.critical_opening
    fd = fd_tangent(law, 0.2 * law.critical_opening, 0.1 * law.critical_sliding, st0, h)
    D = law.evaluate(0.2 * law.critical_opening, 0.1 * law.critical_sliding, st0)[2]
    np.testing.assert_allclose(D, fd, rtol=1e-5, atol=1e-8 * law.initial_stiffness)
    with pytest.raises(ParameterError):
        reg.create("trilinear", knee=1.5)
