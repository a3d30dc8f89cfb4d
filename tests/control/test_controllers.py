"""The controllers: equations against written-out references, closed loops on known
plants (integrated here with RK4, U held over each sample), registry, determinism and
bad input."""

import math

import numpy as np
import pytest
import uvms_control as uc
from scipy.linalg import solve_continuous_lyapunov
from scipy.special import eval_legendre
from uvms_control.asmc_pid_fat import reaching_function
from uvms_control.fat import lyapunov_p0

from uvms_dyn import legendre
from uvms_dyn.errors import ControllerError, InputError

# ---------------------------------------------------------------- helpers


def simulate(controller, T, accel, reference, eta0, eta_dot0=None):
    """Closed loop: the controller every Ts, the plant η̈ = accel(t, η, η̇, U) by one RK4
    step per sample with U held (zero-order hold). Returns a dict of sampled arrays."""
    Ts, n = controller.Ts, controller.n
    eta = np.array(eta0, dtype=float)
    eta_dot = np.zeros(n) if eta_dot0 is None else np.array(eta_dot0, dtype=float)
    steps = round(T / Ts)
    log = {
        key: np.zeros((steps, n))
        for key in ("eta", "eta_dot", "e", "e_dot", "U", "H_hat", "rho_hat")
    }
    log["t"] = Ts * np.arange(steps)
    log["states"] = []
    for k in range(steps):
        t = k * Ts
        ref = reference(t)
        U = controller(t, eta, eta_dot, ref)
        d = controller.diagnostics
        log["eta"][k], log["eta_dot"][k], log["U"][k] = eta, eta_dot, U
        log["e"][k], log["e_dot"][k] = ref.eta_d - eta, ref.eta_d_dot - eta_dot
        if d.H_hat is not None:
            log["H_hat"][k], log["rho_hat"][k] = d.H_hat, d.rho_hat
        if hasattr(controller, "P_hat") and hasattr(controller, "z"):
            log["states"].append((d.s.copy(), controller.P_hat.copy(), controller.rho_hat.copy()))

        def f(tt, x, v, U=U):
            return v, accel(tt, x, v, U)

        h = Ts / 2
        k1x, k1v = f(t, eta, eta_dot)
        k2x, k2v = f(t + h, eta + h * k1x, eta_dot + h * k1v)
        k3x, k3v = f(t + h, eta + h * k2x, eta_dot + h * k2v)
        k4x, k4v = f(t + Ts, eta + Ts * k3x, eta_dot + Ts * k3v)
        eta = eta + Ts / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        eta_dot = eta_dot + Ts / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
    return log


P_TRUE = np.array([2.0, -1.0, 0.5, 0.3, -0.2])  # H(t) = P_TRUEᵀφ(sin 0.2t): in the basis span
OMEGA = 0.2


UNIT_GAIN = {"Q": 1.0}
"""The paper's values with Q = I (the first ``sim`` preset): the FAT gains chosen for the unit-gain
model U = η̈ + H (eq. 4), on which the 1-DOF convergence checks were measured. The ``sim``
presets are now tuned for the shipped arm (benchmarks/tune_presets.py); see
test_sim_presets_are_stable_on_the_unit_gain_plant."""

PID_UNIT_GAIN = {"kp": 3.0, "ki": 1.0, "kd": 3.0}
"""PID gains for the unit-gain double integrator U = η̈: a triple pole at −1 rad/s,
s³ + kd·s² + kp·s + ki = (s + 1)³ (the earlier default; the default is now tuned for the arm
and is only marginally stable on this model: s³ + s² + 20s + 20 = (s + 1)(s² + 20))."""


def lumped_H(t):
    return float(legendre.basis(math.sin(OMEGA * t), 4) @ P_TRUE)


def one_dof_plant(t, eta, eta_dot, U):
    """The paper's nominal model U = η̈ + H(t) (eq. 4), unit input gain."""
    return U - lumped_H(t)


def sine_reference(t, amp=50.0, offset=90.0, period=100.0):
    """Eq. 32 for one joint (amplitude 50°, offset 90°, period 100 s)."""
    w = 2 * np.pi / period
    return uc.Reference(
        np.array([amp * math.sin(w * t) + offset]),
        np.array([amp * w * math.cos(w * t)]),
        np.array([-amp * w * w * math.sin(w * t)]),
    )


def step_reference(target):
    target = np.atleast_1d(np.asarray(target, dtype=float))
    zeros = np.zeros_like(target)
    return lambda t: uc.Reference(target, zeros, zeros)


def lyapunov_V(log, controller, P_true, rho_true):
    """Eq. 21 per sample: ½s² + ½EᵀP0E + ‖P − P̂‖²/(2λ1) + (ρ − ρ̂)²/(2λ2), one joint."""
    p = controller.params
    P0 = controller.P0[0]
    e, e_dot = log["e"][:, 0], log["e_dot"][:, 0]
    V = np.empty(len(log["t"]))
    for k, (s, P_hat, rho_hat) in enumerate(log["states"]):
        E = np.array([e[k], e_dot[k]])
        p_tilde = P_true - P_hat[:, 0]
        V[k] = (
            0.5 * s[0] ** 2
            + 0.5 * E @ P0 @ E
            + p_tilde @ p_tilde / (2 * p.lambda1)
            + (rho_true - rho_hat[0]) ** 2 / (2 * p.lambda2)
        )
    return V


# ---------------------------------------------------------------- Lyapunov matrix P0


def closed_form_p0(a0, a1, q1, q2):
    """AᵀP + PA = −diag(q1, q2) for A = [[0, 1], [−a0, −a1]], solved by hand."""
    p12 = q1 / (2 * a0)
    p22 = (p12 + q2 / 2) / a1
    p11 = a0 * p22 + a1 * p12
    return np.array([[p11, p12], [p12, p22]])


def test_p0_of_the_paper_gains_solves_the_lyapunov_equation():
    c = uc.make_controller("asmc_pid_fat", 4, 1e-3, "paper")
    A = np.array([[0.0, 1.0], [-0.1, -0.5]])
    Q = 400 * np.eye(2)
    for P0 in c.P0:
        np.testing.assert_allclose(A.T @ P0 + P0 @ A, -Q, atol=1e-9)
        assert np.all(np.linalg.eigvalsh(P0) > 0)
        np.testing.assert_allclose(P0, closed_form_p0(0.1, 0.5, 400, 400), rtol=1e-12)
    # the P0 of the paper's gains in docs/controllers.md
    np.testing.assert_allclose(c.P0[0], [[1440, 2000], [2000, 4400]], rtol=1e-12)


def test_p0_of_the_paper_order_variant():
    c = uc.make_controller("asmc_pid_fat", 1, 1e-3, "paper", a_matrix="paper_order")
    np.testing.assert_allclose(c.P0[0], closed_form_p0(0.5, 0.1, 400, 400), rtol=1e-12)
    # docs/controllers.md, departure 7 (paper_order)
    np.testing.assert_allclose(c.P0[0], [[3040, 400], [400, 6000]], rtol=1e-12)


def test_p0_per_joint_gains_and_full_Q():
    rng = np.random.default_rng(3)
    kp, ki, kd = rng.uniform(0.2, 2, 3), rng.uniform(0.05, 1, 3), rng.uniform(0.3, 1, 3)
    Q = np.array([[2.0, 0.5], [0.5, 1.0]])
    c = uc.make_controller("asmc_pid_fat", 3, 1e-3, kp=kp, ki=ki, kd=kd, Q=Q.tolist())
    for i in range(3):
        A = np.array([[0.0, 1.0], [-ki[i] / kd[i], -kp[i] / kd[i]]])
        np.testing.assert_allclose(A.T @ c.P0[i] + c.P0[i] @ A, -Q, atol=1e-12)
        np.testing.assert_allclose(c.P0[i], solve_continuous_lyapunov(A.T, -Q), rtol=1e-10)


def test_the_papers_literal_A_is_rejected():
    with pytest.raises(ControllerError, match=r"not Hurwitz \(eigenvalues \+0\.759.*-0\.659"):
        uc.make_controller("asmc_pid_fat", 4, 1e-3, a_matrix="paper_literal")
    with pytest.raises(ControllerError, match="no positive definite solution P0"):
        lyapunov_p0(np.array([[0.0, 1.0], [0.5, 0.1]]), np.eye(2) * 400, "test")


def test_zero_ki_makes_A_singular_and_is_rejected():
    with pytest.raises(ControllerError, match=r"asmc_pid_fat joint 0: A = .* is not Hurwitz"):
        uc.make_controller("asmc_pid_fat", 1, 1e-3, ki=0.0)


# ---------------------------------------------------------------- reaching function


@pytest.mark.parametrize("sig", ["sigmoid", "sign"])
@pytest.mark.parametrize("alpha", [0.5, 0.2, 1.0])
def test_reaching_function_is_odd_and_continuous(sig, alpha):
    s = np.linspace(-3, 3, 601)
    r = reaching_function(s, 1.5, 1.5, alpha, sig, 10.0)
    np.testing.assert_allclose(
        reaching_function(-s, 1.5, 1.5, alpha, sig, 10.0), -r, rtol=0, atol=0
    )
    assert reaching_function(0.0, 1.5, 1.5, alpha, sig, 10.0) == 0.0
    for delta in (1e-2, 1e-4, 1e-6):  # |r(±δ)| → 0: no jump at s = 0
        assert abs(reaching_function(delta, 1.5, 1.5, alpha, sig, 10.0)) <= 4 * delta**alpha
    away = s[np.abs(s) > 0.05]  # elsewhere r is smooth: a tiny step gives a tiny change
    change = reaching_function(away + 1e-9, 1.5, 1.5, alpha, sig, 10.0) - r[np.abs(s) > 0.05]
    assert np.abs(change).max() < 1e-7


def test_sigmoid_is_the_logistic_form():
    s = np.linspace(-2, 2, 41)
    logistic = 2 / (1 + np.exp(-10 * s)) - 1
    np.testing.assert_allclose(
        reaching_function(s, 0.0, 1.0, 0.0, "sigmoid", 10.0), logistic, atol=1e-15
    )


def test_sign_with_zero_exponent_is_eq14_switching():
    """K1 = 0, K2 = 1, α = 0, sig = sign: r(s) = sign(s), the discontinuous term of eq. 14."""
    s = np.array([-2.0, -1e-9, 0.0, 1e-9, 3.0])
    np.testing.assert_array_equal(reaching_function(s, 0.0, 1.0, 0.0, "sign", 10.0), np.sign(s))


def test_controller_with_sign_reproduces_eq14():
    """Fixed ρ̂ = ρ, no adaptation: U must be eq. 14 written out, with u_c = −(h/kd)·s."""
    kp, ki, kd, h, rho, Ts = 0.5, 0.1, 0.8, 1.3, 2.0, 0.01
    c = uc.make_controller(
        "asmc_pid_fat", 2, Ts, kd=kd, h=h, K1=0.0, K2=1.0, alpha=0.0, sig="sign",
        lambda1=0.0, lambda2=0.0, rho_initial=rho, u_max=1e6,
    )  # fmt: skip
    rng = np.random.default_rng(5)
    z = np.zeros(2)
    for k in range(20):
        eta, eta_dot = rng.normal(size=2), rng.normal(size=2)
        ref = uc.Reference(*rng.normal(size=(3, 2)))
        e, e_dot = ref.eta_d - eta, ref.eta_d_dot - eta_dot
        if k:
            z += Ts * e
        s = kp * e + ki * z + kd * e_dot
        eq14 = (kp * e_dot + ki * e + kd * ref.eta_d_ddot + h * s + rho * np.sign(s)) / kd
        np.testing.assert_allclose(c(k * Ts, eta, eta_dot, ref), eq14 - h / kd * s, rtol=1e-13)


# ---------------------------------------------------------------- eqs. 13, 18-20 written out


class WrittenOutAsmc:
    """An independent numpy version of the law (docs/controllers.md), backward, unsaturated."""

    def __init__(self, g, n, Ts):
        self.g, self.Ts = g, Ts
        A = [
            np.array([[0, 1], [-g["ki"][i] / g["kd"][i], -g["kp"][i] / g["kd"][i]]])
            for i in range(n)
        ]
        self.P0 = [closed_form_p0(-a[1, 0], -a[1, 1], 400.0, 400.0) for a in A]
        self.z, self.P, self.rho = np.zeros(n), np.zeros((g["m"] + 1, n)), np.zeros(n)
        self.first = True

    def __call__(self, t, eta, eta_dot, ref):
        g, Ts = self.g, self.Ts
        e, e_dot = ref.eta_d - eta, ref.eta_d_dot - eta_dot
        if not self.first:
            self.z += Ts * e
        s = g["kp"] * e + g["ki"] * self.z + g["kd"] * e_dot
        gamma = (
            np.array([P0[0, 1] for P0 in self.P0]) * e
            + np.array([P0[1, 1] for P0 in self.P0]) * e_dot
        )
        x = math.sin(g["omega"] * t)
        phi = np.array([eval_legendre(k, x) for k in range(g["m"] + 1)])
        sig = np.tanh(0.5 * g["slope"] * s)
        r = g["K1"] * s + g["K2"] * np.abs(s) ** g["alpha"] * sig
        if not self.first:
            self.P = (self.P + Ts * g["lambda1"] * np.outer(phi, g["kd"] * s + gamma)) / (
                1 + Ts * g["lambda1"] * g["sigma"]
            )
            rho = (self.rho + Ts * g["lambda2"] * (s + gamma / g["kd"]) * r) / (
                1 + Ts * g["lambda2"] * g["sigma"]
            )
            self.rho = np.clip(rho, 0.0, g["rho_max"])
        self.first = False
        H_hat = self.P.T @ phi
        u_c = -(g["h"] / g["kd"]) * s
        U = (
            g["kp"] * e_dot
            + g["ki"] * e
            + g["kd"] * ref.eta_d_ddot
            + g["kd"] * H_hat
            + g["h"] * s
            + self.rho * r
        )
        return U / g["kd"] + u_c, H_hat, s


def test_asmc_equals_the_written_out_equations():
    rng = np.random.default_rng(11)
    n, Ts = 3, 0.005
    ranges = {
        "kp": (0.3, 1.0), "ki": (0.05, 0.3), "kd": (0.5, 1.0), "h": (0, 2), "lambda1": (1, 10),
        "lambda2": (0.5, 2), "K1": (0.5, 2), "K2": (0.5, 2), "sigma": (0, 0.1), "rho_max": (0.5, 2),
    }  # fmt: skip
    g = {key: rng.uniform(low, high, n) for key, (low, high) in ranges.items()}
    g.update(alpha=0.37, slope=7.0, omega=0.3, m=5)
    params = {
        k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in g.items() if k != "slope"
    }
    c = uc.make_controller("asmc_pid_fat", n, Ts, sigmoid_slope=7.0, u_max=1e9, **params)
    reference = WrittenOutAsmc(g, n, Ts)
    for k in range(200):
        t = 1.0 + k * Ts
        eta, eta_dot = rng.normal(scale=3, size=n), rng.normal(size=n)
        ref = uc.Reference(*rng.normal(size=(3, n)))
        U_ref, H_ref, s_ref = reference(t, eta, eta_dot, ref)
        np.testing.assert_allclose(c(t, eta, eta_dot, ref), U_ref, rtol=1e-10, atol=1e-10)
        np.testing.assert_allclose(c.diagnostics.H_hat, H_ref, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(c.diagnostics.s, s_ref, rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(c.rho_hat, reference.rho, rtol=1e-10, atol=1e-12)
    assert np.any(reference.rho == g["rho_max"])  # the projection was active


def test_u_c_readings():
    rng = np.random.default_rng(2)
    eta, eta_dot = rng.normal(size=3), rng.normal(size=3)
    ref = uc.Reference(*rng.normal(size=(3, 3)))
    U = {}
    for reading in ("cancel", "none", "literal"):
        c = uc.make_controller("asmc_pid_fat", 3, 1e-3, u_c=reading, h=2.0, u_max=1e9)
        U[reading] = c(0.0, eta, eta_dot, ref)
        s = c.diagnostics.s
    np.testing.assert_allclose(U["none"] - U["cancel"], 2.0 * s, rtol=1e-12)  # kd = 1
    np.testing.assert_allclose(U["none"] - U["literal"], 2.0 * np.abs(s).sum(), rtol=1e-12)


@pytest.mark.parametrize("step", ["backward", "forward"])
def test_adaptation_step_order(step):
    """backward: U_k uses P̂ updated with sample k; forward: U_k uses P̂ of sample k − 1."""
    rng = np.random.default_rng(4)
    c = uc.make_controller("asmc_pid_fat", 2, 0.01, "sim", u_max=1e9, adaptation_step=step)
    P_previous = np.zeros((5, 2))
    for k in range(30):
        t = k * 0.01
        c(t, rng.normal(size=2), rng.normal(size=2), uc.Reference(*rng.normal(size=(3, 2))))
        phi = np.array([eval_legendre(i, math.sin(0.2 * t)) for i in range(5)])
        used = P_previous if step == "forward" else c.P_hat
        np.testing.assert_allclose(c.diagnostics.H_hat, phi @ used, rtol=1e-12, atol=1e-14)
        assert k == 0 or np.any(c.P_hat != P_previous)
        P_previous = c.P_hat.copy()


# ---------------------------------------------------------------- 1-DOF closed loop, H known


@pytest.fixture(scope="module")
def unit_gain_run():
    """The paper's gains with Q = I on U = η̈ + H(t), H in the span of the basis, 1600 s at
    Ts = 0.02 s (P̂ needs about 50 periods of φ, 2π/ω = 31.4 s, to approach P)."""
    c = uc.make_controller("asmc_pid_fat", 1, 0.02, "paper", **UNIT_GAIN)
    log = simulate(c, 1600.0, one_dof_plant, sine_reference, eta0=[85.0])
    log["H"] = np.array([lumped_H(t) for t in log["t"]])
    return c, log


def window(log, start, end):
    return (log["t"] >= start) & (log["t"] < end)


def test_tracking_error_converges(unit_gain_run):
    _, log = unit_gain_run
    assert np.abs(log["e"][log["t"] < 1]).max() > 4.9  # it started 5° off
    assert np.abs(log["e"][window(log, 300, 400)]).max() < 0.03  # deg; measured 0.012
    assert np.abs(log["e"][window(log, 1500, 1600)]).max() < 0.002  # deg; measured 4.5e-4


def test_H_hat_approaches_H_in_the_basis_span(unit_gain_run):
    c, log = unit_gain_run
    err = np.abs(log["H"] - log["H_hat"][:, 0])
    assert err[window(log, 1500, 1600)].max() < 0.03  # measured 0.0079; H spans 0.6 .. 3.5
    assert err[window(log, 300, 400)].max() < 0.6  # measured 0.29
    p_tilde = [np.linalg.norm(P_TRUE - P[:, 0]) for _, P, _ in log["states"]]
    assert p_tilde[-1] < 0.25  # measured 0.10 (2.6 at 400 s): slow, but P̂ → P
    assert p_tilde[-1] < 0.02 * p_tilde[round(100 / c.Ts)]


def test_rho_hat_stays_in_its_projection_interval(unit_gain_run):
    c, log = unit_gain_run
    assert log["rho_hat"].min() >= 0.0
    assert log["rho_hat"].max() <= c.rho_max[0]
    # the projection was active (docs/controllers.md, departure 14)
    assert log["rho_hat"].max() == c.rho_max[0]


def test_lyapunov_function_of_eq21(unit_gain_run, capsys):
    """V with the true P and ρ = 0 (ε = 0 for H in the span). In continuous time
    V̇ = −½EᵀQE − ρ(s + γ/kd)·r(s), ≤ 0 for ρ = 0; the sampled loop need not be monotone."""
    c, log = unit_gain_run
    V = lyapunov_V(log, c, P_TRUE, rho_true=0.0)
    dV = np.diff(V)
    rising = np.flatnonzero(dV > 0)
    after_first_second = log["t"][1:] > 1.0
    with capsys.disabled():
        print(
            f"\n[eq. 21, rho = 0] V0 = {V[0]:.4g}, V_end = {V[-1]:.4g}; V rose in {rising.size} "
            f"of {dV.size} samples: {np.sum(dV[~after_first_second] > 0)} in the first second "
            f"(largest {dV.max():.4g} = {dV.max() / V[0]:.3g} V0), the rest by at most "
            f"{dV[after_first_second].max():.3g}"
        )
    assert V[-1] < 0.6 * V[0]  # measured 0.46: V_end ≈ ρ_max²/(2λ2), ρ̂ stays at its bound
    assert dV[after_first_second].max() < 1e-6 * V[0]  # measured 3e-11 V0
    V_bound = lyapunov_V(log, c, P_TRUE, rho_true=c.rho_max[0])
    with capsys.disabled():
        print(
            f"[eq. 21, rho = rho_max] V rose in {np.sum(np.diff(V_bound) > 0)} of {dV.size} samples"
        )


def test_paper_gains_track_at_1kHz_with_the_backward_step():
    c = uc.make_controller("asmc_pid_fat", 1, 1e-3, "paper")
    log = simulate(c, 30.0, one_dof_plant, sine_reference, eta0=[85.0])
    late = log["t"] >= 20
    assert np.abs(log["e"][late]).max() < 0.005  # measured 5.5e-4
    assert np.std(np.diff(log["U"][late, 0])) < 0.01  # no chattering; measured 1.4e-4 V


def test_paper_gains_chatter_with_the_forward_step():
    """Spec §1.4's stiffness warning: explicit Euler (one more sample of delay) at 1 kHz."""
    c = uc.make_controller("asmc_pid_fat", 1, 1e-3, "paper", adaptation_step="forward")
    log = simulate(c, 20.0, one_dof_plant, sine_reference, eta0=[85.0])
    late = log["t"] >= 10
    assert np.std(np.diff(log["U"][late, 0])) > 1.0  # measured 13 V per sample
    assert np.mean(np.abs(log["U"][late, 0]) >= 40.0) > 0.3  # bang-bang; measured 72 %


@pytest.mark.parametrize("reconstruction", ["R-A", "R-B"])
def test_fat_zirkohi_tracks_and_estimates(reconstruction):
    c = uc.make_controller(
        "fat_zirkohi", 1, 0.01, "paper", reconstruction=reconstruction, **UNIT_GAIN
    )
    log = simulate(c, 200.0, one_dof_plant, sine_reference, eta0=[85.0])
    late = log["t"] >= 100
    assert np.abs(log["e"][late]).max() < 0.01  # measured 2.5e-3 (R-A), 1.2e-3 (R-B)
    H = np.array([lumped_H(t) for t in log["t"][late]])
    tolerance = 0.2 if reconstruction == "R-A" else 0.6  # R-B's P̂ carries η̈_d + feedback too
    assert np.abs(H - log["H_hat"][late, 0]).max() < tolerance
    np.testing.assert_array_equal(log["rho_hat"], 1.0)  # the fixed bound ρ0
    assert np.std(np.diff(log["U"][late, 0])) > 1.0  # sign(γ) chatters: ≈ 2ρ0 per switch


def test_sim_presets_are_stable_on_the_unit_gain_plant():
    """The arm-tuned ``sim`` presets on U = η̈ + H(t) at the arm's Ts = 10 ms: both track and
    estimate H, without chattering. Unlike the unit-gain set, the faster adaptation makes Ĥ
    follow H with P̂ still far from P after 400 s (‖P − P̂‖ measured 3.0): Ĥ ≈ H along the
    trajectory is what the tracking needs, not P̂ = P."""
    c = uc.make_controller("asmc_pid_fat", 1, 0.01, "sim")
    log = simulate(c, 400.0, one_dof_plant, sine_reference, eta0=[85.0])
    late = window(log, 300, 400)
    H = np.array([lumped_H(t) for t in log["t"]])
    assert np.abs(log["e"][late]).max() < 0.05  # deg; measured 0.028
    assert np.abs(H - log["H_hat"][:, 0])[late].max() < 0.2  # measured 0.099
    assert 0.0 <= log["rho_hat"].min() and log["rho_hat"].max() <= c.rho_max[0]
    assert np.std(np.diff(log["U"][late, 0])) < 0.01  # V per sample; measured 1.8e-3
    V = lyapunov_V(log, c, P_TRUE, rho_true=0.0)
    assert np.diff(V)[log["t"][1:] > 1.0].max() < 1e-6 * V[0]  # measured: never rises after 1 s
    assert V[-1] < 0.01 * V[0]  # measured 2.8e-3

    c = uc.make_controller("fat_zirkohi", 1, 0.01, "sim")
    log = simulate(c, 200.0, one_dof_plant, sine_reference, eta0=[85.0])
    late = log["t"] >= 100
    H = np.array([lumped_H(t) for t in log["t"][late]])
    assert np.abs(log["e"][late]).max() < 0.06  # deg; measured 0.031
    assert np.abs(H - log["H_hat"][late, 0]).max() < 0.3  # measured 0.16
    np.testing.assert_array_equal(log["rho_hat"], c.rho0[0])
    assert np.std(np.diff(log["U"][late, 0])) < 2 * c.rho0[0]  # small ρ0: measured 0.041 V


def test_per_joint_controllers_are_independent():
    """n joints with different gains == n one-joint controllers, bit for bit."""
    rng = np.random.default_rng(8)
    kp, K1 = [0.4, 0.5, 0.9], [1.0, 1.5, 2.0]
    c3 = uc.make_controller("asmc_pid_fat", 3, 0.01, "sim", kp=kp, K1=K1)
    singles = [
        uc.make_controller("asmc_pid_fat", 1, 0.01, "sim", kp=kp[i], K1=K1[i]) for i in range(3)
    ]
    for k in range(100):
        eta, eta_dot = rng.normal(size=3), rng.normal(size=3)
        ref = uc.Reference(*rng.normal(size=(3, 3)))
        U = c3(k * 0.01, eta, eta_dot, ref)
        for i, c in enumerate(singles):
            Ui = c(
                k * 0.01,
                eta[i : i + 1],
                eta_dot[i : i + 1],
                uc.Reference(*(r[i : i + 1] for r in ref)),
            )
            np.testing.assert_array_equal(U[i : i + 1], Ui)


# ---------------------------------------------------------------- saturation and anti-windup


@pytest.mark.parametrize("name", ["asmc_pid_fat", "fat_zirkohi", "pid"])
def test_integrators_are_held_while_saturated(name):
    overrides = {"preset": "sim"} if name != "pid" else {}
    held = uc.make_controller(name, 1, 0.01, **overrides)
    free = uc.make_controller(name, 1, 0.01, anti_windup="none", **overrides)
    ref = uc.Reference(np.array([30.0]), np.zeros(1), np.zeros(1))  # a constant 30° error
    for k in range(200):
        U_held = held(k * 0.01, np.zeros(1), np.zeros(1), ref)
        U_free = free(k * 0.01, np.zeros(1), np.zeros(1), ref)
    assert U_held[0] == 40.0 and U_free[0] == 40.0
    assert held.diagnostics.saturation[0] == 1.0
    states = [(c.z.copy() if hasattr(c, "z") else c.P_hat.copy()) for c in (held, free)]
    held(2.0, np.zeros(1), np.zeros(1), ref)
    free(2.0, np.zeros(1), np.zeros(1), ref)
    after = [(c.z if hasattr(c, "z") else c.P_hat) for c in (held, free)]
    np.testing.assert_array_equal(after[0], states[0])  # held
    assert np.any(after[1] != states[1])  # keeps winding up
    assert held.diagnostics.u_unsaturated[0] < free.diagnostics.u_unsaturated[0]


def test_pid_anti_windup_reduces_overshoot():
    results = {}
    for mode in ("conditional", "none"):
        c = uc.make_controller("pid", 1, 0.01, anti_windup=mode, u_max=5.0, **PID_UNIT_GAIN)
        log = simulate(c, 40.0, lambda t, x, v, U: U, step_reference(20.0), eta0=[0.0])
        results[mode] = log["eta"][:, 0].max() - 20.0
        assert abs(log["e"][-1, 0]) < 0.05
    assert results["conditional"] < 0.5 * results["none"]


# ---------------------------------------------------------------- baselines on a double integrator


@pytest.mark.parametrize(
    "name, overrides, settle, max_relative_overshoot",
    [
        ("pid", PID_UNIT_GAIN, 15.0, 0.3),  # triple pole at −1 rad/s: ≈ 25 % overshoot
        ("smc", {}, 10.0, 0.01),
        ("smc", {"switching": "sign"}, 10.0, 0.01),
    ],
)
def test_baseline_tracks_a_step_on_a_double_integrator(
    name, overrides, settle, max_relative_overshoot
):
    c = uc.make_controller(name, 2, 0.01, **overrides)
    log = simulate(c, 25.0, lambda t, x, v, U: U, step_reference([10.0, -20.0]), eta0=[0.0, 0.0])
    late = log["t"] >= settle
    assert np.abs(log["e"][late]).max() < 0.05  # deg
    overshoot = np.max(np.abs(log["eta"]) - np.array([10.0, 20.0]), axis=0)
    assert np.all(overshoot < max_relative_overshoot * np.array([10.0, 20.0]))
    if overrides.get("switching") == "sign":
        assert np.std(np.diff(log["U"][late, 0])) > 1.0  # sign(s) chatters at the sample rate


class TwoLinkModel:
    """A 2-DOF model in paper units with a configuration-dependent mass matrix."""

    def __init__(self, scale=1.0):
        self.scale = scale

    def mass_matrix(self, eta):
        c2 = math.cos(math.radians(eta[1]))
        return self.scale * np.array([[3.0 + 2.0 * c2, 1.0 + c2], [1.0 + c2, 1.0]]) * 1e-3

    def bias(self, eta, eta_dot):
        s2 = math.sin(math.radians(eta[1]))
        coriolis = (
            1e-6 * s2 * np.array([-eta_dot[1] * (2 * eta_dot[0] + eta_dot[1]), eta_dot[0] ** 2])
        )
        gravity = 0.3 * np.array(
            [math.cos(math.radians(eta[0])), 0.2 * math.cos(math.radians(eta[0] + eta[1]))]
        )
        return self.scale * (coriolis + gravity)


GAIN = np.array([0.05, 0.02])  # actuator gain λ [N m/V]


def test_oracle_cancels_a_known_model_exactly():
    model = TwoLinkModel()
    c = uc.make_controller(
        "computed_torque", 2, 1e-3, model=model, actuator_gain=GAIN, u_max=1e9, omega_n=2.0
    )
    rng = np.random.default_rng(6)
    Kp, Kd = 4.0, 4.0  # ω_n = 2, ζ = 1
    for k in range(50):
        eta, eta_dot = rng.uniform(-90, 90, 2), rng.normal(scale=20, size=2)
        ref = uc.Reference(rng.uniform(-90, 90, 2), rng.normal(size=2), rng.normal(size=2))
        U = c(k * 1e-3, eta, eta_dot, ref)
        eta_ddot = np.linalg.solve(model.mass_matrix(eta), GAIN * U - model.bias(eta, eta_dot))
        e, e_dot = ref.eta_d - eta, ref.eta_d_dot - eta_dot
        np.testing.assert_allclose(
            eta_ddot, ref.eta_d_ddot + Kd * e_dot + Kp * e, rtol=1e-10, atol=1e-9
        )


def test_oracle_closed_loop_follows_the_designed_error_dynamics():
    model = TwoLinkModel()
    c = uc.make_controller(
        "computed_torque", 2, 1e-3, model=model, actuator_gain=GAIN, omega_n=2.0
    )

    def plant(t, eta, eta_dot, U):
        return np.linalg.solve(model.mass_matrix(eta), GAIN * U - model.bias(eta, eta_dot))

    log = simulate(c, 5.0, plant, step_reference([30.0, 50.0]), eta0=[20.0, 45.0])
    e0 = np.array([10.0, 5.0])
    t = log["t"][:, None]
    designed = e0 * (1 + 2.0 * t) * np.exp(-2.0 * t)  # ë + 4ė + 4e = 0, ė(0) = 0
    np.testing.assert_allclose(log["e"], designed, atol=0.02 * 10.0)
    assert np.abs(log["e"][-1]).max() < 0.01


def test_oracle_with_a_perturbed_model_leaves_an_error():
    truth, believed = TwoLinkModel(), TwoLinkModel(scale=0.7)
    c = uc.make_controller(
        "computed_torque", 2, 1e-3, model=believed, actuator_gain=GAIN, omega_n=2.0
    )

    def plant(t, eta, eta_dot, U):
        return np.linalg.solve(truth.mass_matrix(eta), GAIN * U - truth.bias(eta, eta_dot))

    log = simulate(c, 5.0, plant, step_reference([30.0, 50.0]), eta0=[30.0, 50.0])
    assert np.abs(log["e"][-1]).max() > 0.1  # the 30 % gravity error is not compensated


DEADBAND = np.array([3.0, 2.0])  # U₀ [V] of the valves below


def deadband_torque(U):
    """A valve's settled torque without its damping: τ = λ·(U − U₀·sgn U) for |U| > U₀, else 0."""
    return GAIN * np.where(np.abs(U) > DEADBAND, U - DEADBAND * np.sign(U), 0.0)


def test_oracle_sign_compensation_inverts_the_deadband_exactly():
    """The default compensation U = u_lin + U₀·sgn(u_lin) makes the deadband plant exact."""
    model = TwoLinkModel()
    c = uc.make_controller(
        "computed_torque", 2, 1e-3, model=model, actuator_gain=GAIN,
        actuator_deadband=DEADBAND, u_max=1e9, omega_n=2.0,
    )  # fmt: skip
    rng = np.random.default_rng(12)
    for k in range(50):
        eta, eta_dot = rng.uniform(-90, 90, 2), rng.normal(scale=20, size=2)
        ref = uc.Reference(rng.uniform(-90, 90, 2), rng.normal(size=2), rng.normal(size=2))
        U = c(k * 1e-3, eta, eta_dot, ref)
        assert np.all(np.abs(U) > DEADBAND)  # the compensated voltage always leaves the band
        eta_ddot = np.linalg.solve(
            model.mass_matrix(eta), deadband_torque(U) - model.bias(eta, eta_dot)
        )
        e, e_dot = ref.eta_d - eta, ref.eta_d_dot - eta_dot
        np.testing.assert_allclose(
            eta_ddot, ref.eta_d_ddot + 4.0 * e_dot + 4.0 * e, rtol=1e-10, atol=1e-9
        )


def test_oracle_smooth_compensation_is_the_tanh_form():
    common = dict(model=TwoLinkModel(), actuator_gain=GAIN, u_max=1e9)
    smooth = uc.make_controller(
        "computed_torque", 2, 1e-3, actuator_deadband=DEADBAND, deadband_compensation="smooth",
        deadband_smoothing=0.7, **common,
    )  # fmt: skip
    plain = uc.make_controller("computed_torque", 2, 1e-3, deadband_compensation="none", **common)
    for k, (eta, eta_dot, ref) in enumerate(random_inputs(2, 20, seed=13)):
        u_linear = plain(k * 1e-3, eta, eta_dot, ref)
        U = smooth(k * 1e-3, eta, eta_dot, ref)
        np.testing.assert_allclose(U, u_linear + DEADBAND * np.tanh(u_linear / 0.7), rtol=1e-13)


def test_oracle_deadband_compensation_removes_the_steady_state_error():
    """On a plant with a deadband, the uncompensated oracle stops where λ·U₀ balances the
    feedback (e ≈ λU₀/(M·Kp), degrees here); the compensated ones approach the target (the
    smooth form only partly where the static load needs |u_lin| ≲ δ, as on joint 2 here)."""
    model = TwoLinkModel()

    def plant(t, eta, eta_dot, U):
        return np.linalg.solve(
            model.mass_matrix(eta), deadband_torque(U) - model.bias(eta, eta_dot)
        )

    final = {}
    for mode in ("none", "sign", "smooth"):
        c = uc.make_controller(
            "computed_torque", 2, 1e-3, model=model, actuator_gain=GAIN,
            actuator_deadband=DEADBAND, deadband_compensation=mode, omega_n=2.0,
        )  # fmt: skip
        log = simulate(c, 6.0, plant, step_reference([30.0, 50.0]), eta0=[20.0, 45.0])
        final[mode] = np.abs(log["e"][-1]).max()
    assert final["none"] > 1.0  # deg; measured 12.9
    assert final["sign"] < 1e-3 * final["none"]  # measured 8.1e-4 deg
    assert final["smooth"] < 1e-2 * final["none"]  # δ = 0.1 V; measured 2.6e-3 deg


def test_oracle_rejects_a_bad_deadband():
    common = dict(model=TwoLinkModel(), actuator_gain=GAIN)
    with pytest.raises(ControllerError, match=r"actuator_deadband = \[3.0, -1.0\] \[V\], expected"):
        uc.make_controller("computed_torque", 2, 1e-3, actuator_deadband=[3.0, -1.0], **common)
    with pytest.raises(ControllerError, match=r"actuator_deadband \[V\]: expected shape \(2,\)"):
        uc.make_controller("computed_torque", 2, 1e-3, actuator_deadband=[3.0], **common)
    with pytest.raises(ControllerError, match=r"deadband_compensation = 'exact'"):
        uc.make_controller("computed_torque", 2, 1e-3, deadband_compensation="exact", **common)


# ---------------------------------------------------------------- protocol, determinism, reset


def build(name, n=2, Ts=0.01):
    if name == "computed_torque":
        return uc.make_controller(name, n, Ts, model=TwoLinkModel(), actuator_gain=GAIN)
    return uc.make_controller(name, n, Ts)


ALL = ["asmc_pid_fat", "fat_zirkohi", "pid", "smc", "computed_torque"]


def test_registry_lists_every_controller():
    assert set(uc.controller_names()) == set(ALL)
    # pool: the data presets of the calibration (control/uvms_control/presets/pool.toml)
    assert set(uc.registered("asmc_pid_fat").presets) == {"paper", "pool", "sim"}
    assert set(uc.registered("fat_zirkohi").presets) == {"paper", "pool", "sim"}


def test_both_registries_refuse_a_taken_name_and_an_absent_default_preset():
    from uvms_control.dp_pid import DpPid
    from uvms_control.pid import Pid
    from uvms_control.vehicle_base import register_vehicle_controller

    joint, vehicle = uc.registered("pid"), uc.vehicle_base.registered_vehicle_controller("dp_pid")
    with pytest.raises(ControllerError, match="controller 'pid' is already registered"):
        uc.register(Pid, joint.presets, joint.default_preset)
    with pytest.raises(ControllerError, match="controller 'dp_pid' is already registered"):
        register_vehicle_controller(DpPid, vehicle.presets, vehicle.default_preset)
    with pytest.raises(ControllerError, match="fresh: default preset 'sim' not in \\['paper'\\]"):
        uc.registry.check_registration("fresh", {"paper": None}, "sim", {})


def random_inputs(n, count, seed):
    rng = np.random.default_rng(seed)
    return [
        (rng.normal(scale=5, size=n), rng.normal(size=n), uc.Reference(*rng.normal(size=(3, n))))
        for _ in range(count)
    ]


def run(controller, inputs):
    outputs = []
    for k, (eta, eta_dot, ref) in enumerate(inputs):
        U = controller(0.3 + k * controller.Ts, eta, eta_dot, ref)
        outputs.append((U, controller.diagnostics))
    return outputs


def assert_identical(a, b):
    for (Ua, da), (Ub, db) in zip(a, b, strict=True):
        np.testing.assert_array_equal(Ua, Ub)
        for fa, fb in zip(da, db, strict=True):
            if fa is None:
                assert fb is None
            else:
                np.testing.assert_array_equal(fa, fb)


@pytest.mark.parametrize("name", ALL)
def test_determinism_and_reset(name):
    inputs = random_inputs(2, 60, seed=9)
    first = build(name)
    assert isinstance(first, uc.Controller)
    reference = run(first, inputs)
    assert_identical(run(build(name), inputs), reference)  # same inputs ⇒ bit-identical
    first.reset()
    assert first.diagnostics is None
    assert_identical(run(first, inputs), reference)  # reset() restores the initial state


@pytest.mark.parametrize("name", ALL)
def test_diagnostics_declare_their_fields_and_are_finite(name):
    c = build(name)
    for eta, eta_dot, ref in random_inputs(2, 1, seed=1):
        U = c(0.0, eta, eta_dot, ref)
    d = c.diagnostics
    provided = {f for f in ("s", "H_hat", "rho_hat", "P_hat") if getattr(d, f) is not None}
    assert provided == c.diagnostic_fields
    for f in provided:
        assert np.all(np.isfinite(getattr(d, f)))
    np.testing.assert_array_equal(U, np.clip(d.u_unsaturated, -40, 40))
    assert d.saturation.shape == (2,)


def test_reset_restores_initial_states():
    c = uc.make_controller("asmc_pid_fat", 2, 0.01, rho_initial=0.5)
    run(c, random_inputs(2, 20, seed=3))
    assert np.any(c.P_hat != 0) and np.any(c.z != 0)
    c.reset()
    np.testing.assert_array_equal(c.P_hat, 0.0)
    np.testing.assert_array_equal(c.z, 0.0)
    np.testing.assert_array_equal(c.rho_hat, 0.5)


def test_diagnostics_are_snapshots():
    c = uc.make_controller("asmc_pid_fat", 2, 0.01)
    inputs = random_inputs(2, 3, seed=4)
    c(0.0, *inputs[0])
    c(0.01, *inputs[1])
    kept = c.diagnostics
    P_kept = kept.P_hat.copy()
    c(0.02, *inputs[2])
    np.testing.assert_array_equal(kept.P_hat, P_kept)


# ---------------------------------------------------------------- parameters from mappings


def test_params_from_a_scenario_mapping():
    params = uc.asmc_pid_fat.AsmcPidFatParams.from_mapping(
        {"kd": [1.0, 0.9, 0.8, 0.7], "sig": "sign", "m": 6}
    )
    assert params.kd == (1.0, 0.9, 0.8, 0.7) and params.sig == "sign" and params.m == 6
    c = uc.asmc_pid_fat.AsmcPidFat(params, 4, 1e-3)
    np.testing.assert_array_equal(c.kd, [1.0, 0.9, 0.8, 0.7])
    assert c.P_hat.shape == (7, 4)
    assert uc.preset_params("asmc_pid_fat", "sim").Q == ((10.0, 0.0), (0.0, 10.0))


# ---------------------------------------------------------------- bad input


def test_unknown_controller_lists_the_valid_ones():
    with pytest.raises(
        ControllerError,
        match="unknown controller 'asmc'; valid controllers: asmc_pid_fat, computed_torque",
    ):
        uc.make_controller("asmc", 4, 1e-3)


def test_unknown_preset_lists_the_valid_ones():
    valid = "unknown preset 'fast'; valid presets: paper, pool, sim"
    with pytest.raises(ControllerError, match=valid):
        uc.make_controller("asmc_pid_fat", 4, 1e-3, "fast")


def test_unknown_parameter_suggests_the_nearest():
    with pytest.raises(
        ControllerError,
        match=r"unknown parameter 'kdd' \(did you mean 'kd'\?\); valid parameters: u_max",
    ):
        uc.make_controller("asmc_pid_fat", 4, 1e-3, kdd=1.0)
    with pytest.raises(ControllerError, match=r"unknown parameter 'lamda1'.*'lambda1'"):
        uc.asmc_pid_fat.AsmcPidFatParams.from_mapping({"lamda1": 3})


def test_unknown_option_value_lists_the_choices():
    with pytest.raises(
        ControllerError,
        match="u_c = 'cancle' is not a valid option; choose one of 'cancel', 'none', 'literal'",
    ):
        uc.make_controller("asmc_pid_fat", 4, 1e-3, u_c="cancle")
    with pytest.raises(ControllerError, match=r"reconstruction = 'R-C'.*'R-A', 'R-B'"):
        uc.make_controller("fat_zirkohi", 4, 1e-3, reconstruction="R-C")


def test_wrong_number_of_per_joint_values():
    with pytest.raises(
        ControllerError, match=r"asmc_pid_fat: kd has 4 values \(1.0, 1.0, 1.0, 1.0\) for 5 joints"
    ):
        uc.make_controller("asmc_pid_fat", 5, 1e-3, kd=[1.0] * 4)


@pytest.mark.parametrize("value", [0.0, -1.0, float("nan"), "1", True])
def test_non_positive_kd_is_rejected(value):
    with pytest.raises(
        ControllerError,
        match=r"asmc_pid_fat: kd = .*, expected a (finite number > 0|number or one number per)",
    ):
        uc.make_controller("asmc_pid_fat", 4, 1e-3, kd=value)


def test_bad_entry_in_a_per_joint_sequence_names_its_index():
    with pytest.raises(
        ControllerError, match=r"pid: kp\[2\] = -3.0, expected a finite number >= 0"
    ):
        uc.make_controller("pid", 4, 1e-3, kp=[1.0, 2.0, -3.0, 4.0])


def test_bad_weight_matrix():
    with pytest.raises(ControllerError, match=r"Q = .* is not positive definite"):
        uc.make_controller("asmc_pid_fat", 1, 1e-3, Q=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(ControllerError, match=r"Q = .* is not symmetric"):
        uc.make_controller("asmc_pid_fat", 1, 1e-3, Q=[[1.0, 0.2], [0.0, 1.0]])


def test_other_bad_parameters():
    with pytest.raises(ControllerError, match=r"rho_initial = \[20.0\] exceeds rho_max"):
        uc.make_controller("asmc_pid_fat", 1, 1e-3, rho_initial=20.0)
    with pytest.raises(ControllerError, match=r"m = 2\.5, expected an integer >= 0"):
        uc.make_controller("asmc_pid_fat", 1, 1e-3, m=2.5)
    with pytest.raises(ControllerError, match=r"alpha = 1.5, expected a number in \[0, 1\]"):
        uc.make_controller("asmc_pid_fat", 1, 1e-3, alpha=1.5)
    with pytest.raises(ControllerError, match=r"Ts .* must be a number > 0"):
        uc.make_controller("pid", 1, 0.0)
    with pytest.raises(ControllerError, match=r"n \(joint count\) must be an integer >= 1, got 0"):
        uc.make_controller("pid", 0, 1e-3)
    with pytest.raises(ControllerError, match="must be a mapping"):
        uc.pid.PidParams().with_overrides([("kp", 1.0)])
    with pytest.raises(ControllerError, match="params must be a PidParams, got SmcParams"):
        uc.pid.Pid(uc.smc.SmcParams(), 1, 1e-3)


@pytest.mark.parametrize("name", ALL)
def test_non_finite_measurement_is_named(name):
    c = build(name)
    ref = uc.Reference(np.zeros(2), np.zeros(2), np.zeros(2))
    with pytest.raises(InputError, match=f"{name}: eta_dot: entry 1 is nan"):
        c(0.0, np.zeros(2), np.array([0.0, np.nan]), ref)
    with pytest.raises(InputError, match=f"{name}: ref.eta_d_ddot: entry 0 is inf"):
        c(
            0.0,
            np.zeros(2),
            np.zeros(2),
            uc.Reference(np.zeros(2), np.zeros(2), np.array([np.inf, 0.0])),
        )
    with pytest.raises(InputError, match=rf"{name}: eta: expected shape \(2,\), got shape \(3,\)"):
        c(0.0, np.zeros(3), np.zeros(2), ref)
    with pytest.raises(InputError, match="ref must be a Reference"):
        c(0.0, np.zeros(2), np.zeros(2), None)
    assert c.diagnostics is None  # nothing was integrated by the rejected calls
    c(0.0, [0.0, 1.0], (0.0, 0.0), uc.Reference([1, 2], [0, 0], [0, 0]))  # sequences are accepted


def test_calls_must_be_one_sample_apart():
    c = uc.make_controller("asmc_pid_fat", 1, 0.01)
    ref = uc.Reference(np.ones(1), np.zeros(1), np.zeros(1))
    c(0.0, np.zeros(1), np.zeros(1), ref)
    with pytest.raises(
        ControllerError, match=r"called at t = 0.03 s after t = 0.0 s .* Ts = 0.01 s"
    ):
        c(0.03, np.zeros(1), np.zeros(1), ref)
    c(0.01, np.zeros(1), np.zeros(1), ref)  # the correct next sample still works
    c.reset()
    c(5.0, np.zeros(1), np.zeros(1), ref)  # after reset any start time


def test_oracle_needs_a_model_and_checks_its_outputs():
    with pytest.raises(ControllerError, match=r"model must have mass_matrix\(eta\)"):
        uc.make_controller("computed_torque", 2, 1e-3, actuator_gain=GAIN)
    with pytest.raises(
        ControllerError, match=r"actuator_gain = \[0.05, -1.0\] \[N m/V\], expected every entry > 0"
    ):
        uc.make_controller(
            "computed_torque", 2, 1e-3, model=TwoLinkModel(), actuator_gain=[0.05, -1.0]
        )
    with pytest.raises(ControllerError, match=r"actuator_gain \[N m/V\]: expected shape \(2,\)"):
        uc.make_controller("computed_torque", 2, 1e-3, model=TwoLinkModel(), actuator_gain=[0.05])

    class WrongShape(TwoLinkModel):
        def bias(self, eta, eta_dot):
            return np.zeros(3)

    c = uc.make_controller("computed_torque", 2, 1e-3, model=WrongShape(), actuator_gain=GAIN)
    with pytest.raises(ControllerError, match=r"model.bias shape \(3,\) \(expected \(2,\)\)"):
        c(0.0, np.zeros(2), np.zeros(2), uc.Reference(np.zeros(2), np.zeros(2), np.zeros(2)))
