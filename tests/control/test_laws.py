"""The compiled laws (uvms_control.laws): per-sample calls, law_step driven directly by a
loop (plain Python and compiled) and synchronise() give the same bits; the controllers'
states are views into the law's state array; the packing layouts."""

import numpy as np
import pytest
import uvms_control as uc
from numba import njit, types
from uvms_control import laws
from uvms_control.laws import law_step
from uvms_control.params import ControllerParams

from uvms_dyn.errors import ControllerError, InputError

N, TS, T0 = 3, 0.01, 0.3

CASES = {
    "pid": ("pid", None, {}),
    "pid anti_windup none": ("pid", None, {"anti_windup": "none", "kp": [5.0, 20.0, 40.0]}),
    "smc": ("smc", None, {}),
    "smc sign": ("smc", None, {"switching": "sign", "Phi": [0.5, 1.0, 2.0]}),
    "asmc paper": ("asmc_pid_fat", "paper", {}),
    "asmc sim": ("asmc_pid_fat", "sim", {}),
    "asmc sig sign": ("asmc_pid_fat", "sim", {"sig": "sign"}),
    "asmc u_c none": ("asmc_pid_fat", "sim", {"u_c": "none"}),
    "asmc u_c literal": ("asmc_pid_fat", "sim", {"u_c": "literal"}),
    "asmc forward": ("asmc_pid_fat", "sim", {"adaptation_step": "forward"}),
    "asmc anti_windup none": ("asmc_pid_fat", "sim", {"anti_windup": "none"}),
    "asmc paper_order": ("asmc_pid_fat", "paper", {"a_matrix": "paper_order"}),
    "asmc sigma m=6": ("asmc_pid_fat", "sim", {"sigma": [0, 0.1, 1], "rho_initial": 0.02, "m": 6}),
    "fat paper": ("fat_zirkohi", "paper", {}),
    "fat sim": ("fat_zirkohi", "sim", {}),
    "fat R-B": ("fat_zirkohi", "sim", {"reconstruction": "R-B"}),
    "fat saturation": ("fat_zirkohi", "sim", {"switching": "saturation"}),
    "fat forward m=2": ("fat_zirkohi", "paper", {"adaptation_step": "forward", "m": 2}),
    "fat anti_windup none": ("fat_zirkohi", "sim", {"anti_windup": "none", "sigma": 0.3}),
}

STATES = ("z", "P_hat", "rho_hat")


def build(case):
    name, preset, overrides = CASES[case]
    return uc.make_controller(name, N, TS, preset, **overrides)


def saturating_inputs(samples, seed=7):
    """Measurements and references alternating between small and saturating errors."""
    rng = np.random.default_rng(seed)
    eta = np.cumsum(rng.normal(scale=0.2, size=(samples, N)), axis=0)
    scale = np.where((np.arange(samples) // 40) % 2, 20.0, 0.5)[:, None]
    eta_dot = rng.normal(size=(samples, N)) * scale
    eta_d = eta + rng.normal(size=(samples, N)) * scale
    eta_d_dot = rng.normal(size=(samples, N)) * scale
    eta_d_ddot = rng.normal(size=(samples, N)) * scale
    return eta, eta_dot, eta_d, eta_d_dot, eta_d_ddot


def per_sample(controller, inputs, first_sample=0, count=None):
    """Call the controller at samples first_sample … (t_k = T0 + k·Ts); U and diagnostics."""
    eta, eta_dot, eta_d, eta_d_dot, eta_d_ddot = inputs
    stop = eta.shape[0] if count is None else first_sample + count
    outputs = []
    for k in range(first_sample, stop):
        ref = uc.Reference(eta_d[k], eta_d_dot[k], eta_d_ddot[k])
        U = controller(T0 + k * TS, eta[k], eta_dot[k], ref)
        outputs.append((U, controller.diagnostics))
    return outputs


def drive(code, params, state, n, t0, Ts, E, E_dot, DDOT, u_max, log):
    """A closed loop's use of law_step: saturation as ControllerBase.__call__ does it.

    log[k] rows: U, u_unsaturated, saturation, s, H_hat, rho_hat (each n wide).
    """
    saturation = np.zeros(n)
    u = np.empty(n)
    s = np.empty(n)
    H_hat = np.empty(n)
    rho_hat = np.empty(n)
    for k in range(E.shape[0]):
        law_step(
            code, params, state, n, t0 + k * Ts, k == 0, E[k], E_dot[k], DDOT[k], saturation,
            u, s, H_hat, rho_hat,
        )  # fmt: skip
        for i in range(n):
            clipped = min(max(u[i], -u_max[i]), u_max[i])
            saturation[i] = np.sign(u[i] - clipped)
            log[k, 0, i] = clipped
            log[k, 1, i] = u[i]
            log[k, 2, i] = saturation[i]
            log[k, 3, i] = s[i]
            log[k, 4, i] = H_hat[i]
            log[k, 5, i] = rho_hat[i]


drive_compiled = njit(cache=True)(drive)


def driven(controller, inputs, compiled=True):
    """Run the controller's compiled law over all samples with drive(); its log."""
    eta, eta_dot, eta_d, eta_d_dot, eta_d_ddot = inputs
    law = controller.compiled_law
    log = np.empty((eta.shape[0], 6, N))
    loop = drive_compiled if compiled else drive
    loop(
        law.code, law.params, law.state, N, T0, TS, eta_d - eta, eta_d_dot - eta_dot,
        np.ascontiguousarray(eta_d_ddot), controller.u_max, log,
    )  # fmt: skip
    return log


def assert_same_diagnostics(a, b):
    assert a._fields == b._fields
    for field, x, y in zip(a._fields, a, b, strict=True):
        if x is None:
            assert y is None, field
        else:
            np.testing.assert_array_equal(x, y, err_msg=field, strict=True)


def assert_same_states(a, b):
    for name in STATES:
        if hasattr(a, name):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name), strict=True)


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled loop", "Python loop"])
@pytest.mark.parametrize("case", CASES)
def test_per_sample_calls_equal_law_step_driven_directly(case, compiled):
    inputs = saturating_inputs(400)
    reference = build(case)
    outputs = per_sample(reference, inputs)
    saturated = np.array([d.saturation for _, d in outputs])
    assert 0.05 < np.mean(saturated != 0.0) < 0.995  # both branches of the anti-windup ran
    subject = build(case)
    log = driven(subject, inputs, compiled)
    nan = np.full(N, np.nan)
    for k, (U, d) in enumerate(outputs):
        np.testing.assert_array_equal(log[k, 0], U, strict=True)
        np.testing.assert_array_equal(log[k, 1], d.u_unsaturated, strict=True)
        np.testing.assert_array_equal(log[k, 2], d.saturation, strict=True)
        for row, field in ((3, d.s), (4, d.H_hat), (5, d.rho_hat)):
            np.testing.assert_array_equal(log[k, row], nan if field is None else field)
    assert_same_states(subject, reference)  # the loop advanced the object's own states
    if reference.diagnostics.P_hat is not None:
        np.testing.assert_array_equal(subject.P_hat, reference.diagnostics.P_hat)


@pytest.mark.parametrize("case", CASES)
def test_synchronise_leaves_the_object_as_if_called_per_sample(case):
    inputs = saturating_inputs(260, seed=11)
    chunk = 250
    reference = build(case)
    per_sample(reference, inputs, count=chunk)
    subject = build(case)
    log = driven(subject, tuple(x[:chunk] for x in inputs))
    t_last = T0 + (chunk - 1) * TS
    subject.synchronise(t_last, log[-1, 2], log[-1, 1], log[-1, 3], log[-1, 4], log[-1, 5])
    assert subject._t_previous == reference._t_previous
    np.testing.assert_array_equal(subject._saturation, reference._saturation, strict=True)
    assert_same_diagnostics(subject.diagnostics, reference.diagnostics)
    assert_same_states(subject, reference)
    log[-1] = np.nan  # synchronise copied its arguments
    assert np.all(np.isfinite(subject.diagnostics.u_unsaturated))
    for (U_a, d_a), (U_b, d_b) in zip(
        per_sample(subject, inputs, chunk), per_sample(reference, inputs, chunk), strict=True
    ):  # the following samples continue identically
        np.testing.assert_array_equal(U_a, U_b, strict=True)
        assert_same_diagnostics(d_a, d_b)
    assert_same_states(subject, reference)
    with pytest.raises(ControllerError, match="must be called every Ts"):
        subject(t_last, *(x[0] for x in inputs[:2]), uc.Reference(*(x[0] for x in inputs[2:])))


def test_synchronise_rejects_bad_input_and_controllers_without_a_law():
    c = uc.make_controller("asmc_pid_fat", 2, 0.01, "sim")
    good = np.zeros(2)
    with pytest.raises(InputError, match=r"synchronise: saturation = \[0.5, 0.0\], expected"):
        c.synchronise(1.0, [0.5, 0.0], good, good, good, good)
    with pytest.raises(InputError, match=r"synchronise: H_hat: entry 1 is nan"):
        c.synchronise(1.0, good, good, good, [0.0, np.nan], good)
    with pytest.raises(InputError, match=r"synchronise: u_unsaturated: expected shape \(2,\)"):
        c.synchronise(1.0, good, np.zeros(3), good, good, good)
    with pytest.raises(InputError, match="synchronise: t = inf"):
        c.synchronise(np.inf, good, good, good, good, good)
    assert c.diagnostics is None and c._t_previous is None  # nothing was set
    pid = uc.make_controller("pid", 2, 0.01)
    pid.synchronise(1.0, good, good, np.full(2, np.nan), np.full(2, np.nan), np.full(2, np.nan))
    assert pid.diagnostics.s is None  # pid provides no s: the kernel's NaN is ignored

    class Plain(uc.ControllerBase):  # a user's controller: no compiled law
        name = "plain"

        def _control(self, t, e, e_dot, eta_d_ddot, eta, eta_dot):
            return e, uc.Estimates()

    plain = Plain(ControllerParams(), 2, 0.01)
    assert plain.compiled_law is None
    with pytest.raises(ControllerError, match="plain: has no compiled law"):
        plain.synchronise(1.0, good, good, good, good, good)


@pytest.mark.parametrize("case", ["pid", "asmc sigma m=6", "fat forward m=2"])
def test_state_attributes_are_views_into_the_law_state(case):
    c = build(case)
    law = c.compiled_law
    names = [name for name in STATES if hasattr(c, name)]
    for name in names:
        assert np.shares_memory(getattr(c, name), law.state)
    eta, eta_dot, eta_d, eta_d_dot, eta_d_ddot = saturating_inputs(2)
    before = {name: getattr(c, name).copy() for name in names}
    outputs = [np.empty(N) for _ in range(4)]
    for k in range(2):
        law_step(
            law.code, law.params, law.state, N, T0 + k * TS, k == 0, eta_d[k] - eta[k],
            eta_d_dot[k] - eta_dot[k], eta_d_ddot[k], np.zeros(N), *outputs,
        )  # fmt: skip
    assert any(np.any(getattr(c, name) != before[name]) for name in names)  # seen through the view
    state = law.state
    c.reset()
    assert c.compiled_law.state is state  # refilled in place
    np.testing.assert_array_equal(c.compiled_law.state, laws_initial_state(c))
    for name in names:
        assert np.shares_memory(getattr(c, name), state)
        np.testing.assert_array_equal(getattr(c, name), before[name])


def test_the_oracles_model_terms_are_views_into_its_law_state():
    """computed_torque's law reads M and b from its state; a compiled loop writes them there."""

    class Model:
        def mass_matrix(self, eta):
            return np.array([[2.0, 0.5], [0.5, 1.0]])

        def bias(self, eta, eta_dot):
            return np.array([0.3, -0.2])

    oracle = uc.make_controller(
        "computed_torque", 2, 0.01, model=Model(), actuator_gain=[0.5, 2.0], omega_n=3.0
    )
    law = oracle.compiled_law
    mass, bias = oracle.model_terms
    assert np.shares_memory(mass, law.state) and np.shares_memory(bias, law.state)
    e, e_dot, eta_d_ddot = np.array([1.0, -2.0]), np.array([0.5, 0.25]), np.array([3.0, -1.0])
    oracle(0.0, -e, -e_dot, uc.Reference(np.zeros(2), np.zeros(2), eta_d_ddot))
    np.testing.assert_array_equal(mass, Model().mass_matrix(None))  # written by the call
    written = Model().mass_matrix(None) @ (eta_d_ddot + 6.0 * e_dot + 9.0 * e) + bias
    np.testing.assert_allclose(oracle.diagnostics.u_unsaturated, written / [0.5, 2.0], rtol=1e-12)
    mass[:] = np.eye(2)  # as a compiled model writes its terms: the law reads them
    outputs = [np.empty(2) for _ in range(4)]
    law_step(law.code, law.params, law.state, 2, 0.01, False, e, e_dot, eta_d_ddot, np.zeros(2),
             *outputs)  # fmt: skip
    expected = (eta_d_ddot + 6.0 * e_dot + 9.0 * e + bias) / [0.5, 2.0]
    np.testing.assert_allclose(outputs[0], expected, rtol=1e-12)
    assert np.isnan(outputs[1:]).all()  # no s, Ĥ, ρ̂
    oracle.reset()
    assert oracle.compiled_law.state is law.state and not law.state.any()


def laws_initial_state(c):
    """The packed initial state of a controller, written out: zeros, ρ̂(0) for asmc_pid_fat."""
    if c.name == "asmc_pid_fat":
        m = c.params.m
        return laws.ASMC_STATE.pack(N, m, {"z": 0.0, "rho_hat": c.rho_initial, "P_hat": 0.0})
    return np.zeros(c.compiled_law.state.size)


LAYOUTS = {
    "pid": (laws.PID, laws.PID_PARAMS, laws.PID_STATE),
    "smc": (laws.SMC, laws.SMC_PARAMS, laws.SMC_STATE),
    "asmc_pid_fat": (laws.ASMC_PID_FAT, laws.ASMC_PARAMS, laws.ASMC_STATE),
    "fat_zirkohi": (laws.FAT_ZIRKOHI, laws.FAT_PARAMS, laws.FAT_STATE),
}


@pytest.mark.parametrize("name", LAYOUTS)
def test_the_packed_arrays_follow_the_layouts(name):
    n, m = 3, 5
    code, params_layout, state_layout = LAYOUTS[name]
    c = uc.make_controller(name, n, TS, **({"m": m} if state_layout.blocks else {}))
    law = c.compiled_law
    assert law.code == code
    assert law.params.shape == (params_layout.size(n, m),) and law.params.dtype == np.float64
    assert law.state.shape == (state_layout.size(n, m),) and law.state.dtype == np.float64
    for layout in (params_layout, state_layout):
        offsets = layout.offsets(n, m)
        assert list(offsets) == list(layout.scalars + layout.vectors + layout.blocks)
        stops = [0] + [stop for _, stop in offsets.values()]
        assert [start for start, _ in offsets.values()] == stops[:-1]  # tiled, in order
        sizes = [stop - start for start, stop in offsets.values()]
        expected = [1] * len(layout.scalars) + [n] * len(layout.vectors)
        assert sizes == expected + [(m + 1) * n] * len(layout.blocks)
    for key in ("kp", "Lambda", "k1"):  # a per-joint gain sits where the layout says
        if key in params_layout.names:
            start, stop = params_layout.offsets(n, m)[key]
            np.testing.assert_array_equal(law.params[start:stop], getattr(c, key))


def test_pack_and_view_round_trip_and_reject_bad_fields():
    layout = laws.Layout(scalars=("a", "b"), vectors=("v",), blocks=("P",))
    n, m = 2, 1
    P = np.arange(4.0).reshape(2, 2)
    packed = layout.pack(n, m, {"a": 1.0, "b": True, "v": [5.0, 6.0], "P": P})
    np.testing.assert_array_equal(packed, [1.0, 1.0, 5.0, 6.0, 0.0, 1.0, 2.0, 3.0])
    np.testing.assert_array_equal(layout.view(packed, "P", n, m), P)
    view = layout.view(packed, "v", n, m)
    view[:] = -1.0
    assert packed[2] == packed[3] == -1.0
    with pytest.raises(ControllerError, match=r"pack: fields \['a', 'v'\] given"):
        layout.pack(n, m, {"a": 1.0, "v": 0.0})
    with pytest.raises(ControllerError, match=r"field 'v' has shape \(3,\), expected \(2,\)"):
        layout.pack(n, m, {"a": 1.0, "b": 0.0, "v": [1.0, 2.0, 3.0], "P": 0.0})


def test_unknown_law_code_is_an_error():
    z = np.zeros(1)
    with pytest.raises(ValueError, match="unknown law code"):
        law_step(99, z, z, 1, 0.0, True, z, z, z, z, z.copy(), z.copy(), z.copy(), z.copy())


def test_law_step_has_one_compiled_signature():
    """Per-sample calls of every law and the loops above use one specialisation."""
    for case in CASES:
        per_sample(build(case), saturating_inputs(3))
    driven(build("asmc sim"), saturating_inputs(3))
    array = types.float64[::1]
    expected = (types.int64, array, array, types.int64, types.float64, types.boolean)
    assert law_step.signatures == [expected + (array,) * 8]
