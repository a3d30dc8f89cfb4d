"""Controllers as users name them: NAME[@PRESET], package.module:NAME[@PRESET], entry points."""

from __future__ import annotations

import sys
import textwrap
from importlib import metadata

import pytest
from uvms_control import controller_names

from uvms_dyn.errors import ControllerError
from uvms_dyn.experiment import controller_spec
from uvms_dyn.experiment.build import build_plant, make_controller_for
from uvms_dyn.experiment.controller_spec import (
    ENTRY_POINT_GROUP,
    ControllerSpec,
    parse_controller,
    resolve_controller,
)
from uvms_dyn.experiment.loop import simulate
from uvms_dyn.experiment.scenario import load_scenario, with_duration

USER_MODULE = '''
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
from uvms_control import ControllerBase, Estimates, register
from uvms_control.params import ControllerParams, per_joint


@dataclass(frozen=True)
class GainParams(ControllerParams):
    controller: ClassVar[str] = "{name}"
    k: float = per_joint(2.0, "nonnegative")


class Gain(ControllerBase):
    name: ClassVar[str] = "{name}"
    Params: ClassVar[type[ControllerParams]] = GainParams
    context_arguments = {context}

    def __init__(self, params, n, Ts, **context):
        super().__init__(params, n, Ts)
        self.k = params.joint_values("k", n)
        self.context = context

    def _control(self, t, e, e_dot, eta_d_ddot, eta, eta_dot):
        return self.k * e, Estimates()


register(Gain, {{"soft": GainParams(k=1.0), "stiff": GainParams(k=8.0)}}, "soft",
         context_arguments={context})
'''


def user_module(folder, module, name, context=()):
    """Write a package ``module`` (dotted) under ``folder`` registering controller ``name``."""
    *packages, leaf = module.split(".")
    path = folder
    for package in packages:
        path = path / package
        path.mkdir(exist_ok=True)
        (path / "__init__.py").write_text("")
    (path / f"{leaf}.py").write_text(textwrap.dedent(
        USER_MODULE.format(name=name, context=tuple(context))))  # fmt: skip


@pytest.mark.parametrize(
    ("text", "name", "preset", "module"),
    [
        ("pid", "pid", None, None),
        ("asmc_pid_fat@sim", "asmc_pid_fat", "sim", None),
        ("my.pkg.ctrl:gain", "my.pkg.ctrl:gain", None, "my.pkg.ctrl"),
        (" my_ctrl:gain@stiff-2 ", "my_ctrl:gain", "stiff-2", "my_ctrl"),
    ],
)
def test_the_syntax_is_read_into_name_preset_and_module(text, name, preset, module):
    spec = parse_controller(text)
    assert (spec.name, spec.preset, spec.module) == (name, preset, module)
    assert spec.registry_name == name.rpartition(":")[2]
    assert spec.label == text.strip()


@pytest.mark.parametrize("text", ["", "pid@", "@sim", "a:b:c", "1pid", "pkg.:x", "pid@a b", 7])
def test_anything_else_is_a_controller_error_showing_the_form(text):
    with pytest.raises(ControllerError, match=r"expected NAME, NAME@PRESET or package.module"):
        parse_controller(text)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("pdi", r"unknown controller 'pdi' \(did you mean 'pid'\?\); valid controllers: "),
        ("pid@paper", r"pid: unknown preset 'paper'; valid presets: default"),
        ("no_such_package.ctrl:x", r"no module 'no_such_package' \(on sys.path and in the wor"),
        ("json:gain", r"module 'json' registers no controller 'gain' \(registered: asmc_pid_fat"),
    ],
)
def test_resolving_names_what_is_wrong(text, message):
    with pytest.raises(ControllerError, match=message):
        resolve_controller(text)


def test_a_module_in_the_working_directory_registers_its_controller(
    tmp_path, monkeypatch, fresh_registry
):
    user_module(tmp_path, "userpkg.gain", "gain")
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", [p for p in sys.path if p not in ("", ".", str(tmp_path))])
    spec = resolve_controller("userpkg.gain:gain@stiff")
    assert spec == ControllerSpec("userpkg.gain:gain", "stiff")
    assert "gain" in controller_names()
    scenario = with_duration(load_scenario("any_sine"), 0.5)
    ctrl = make_controller_for(scenario, "userpkg.gain:gain@stiff", build_plant(scenario))
    assert (ctrl.name, ctrl.k.tolist()) == ("gain", [8.0] * scenario.n)
    record = simulate(scenario, "userpkg.gain:gain@stiff", progress=False)
    assert record.controller == "gain"
    assert record.provenance["controller"] == "userpkg.gain:gain@stiff"
    assert record.provenance["preset"] == "stiff"


def test_a_module_that_fails_while_importing_is_named(tmp_path, monkeypatch, fresh_registry):
    (tmp_path / "broken_ctrl.py").write_text("raise RuntimeError('half written')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ControllerError, match=r"importing 'broken_ctrl' failed: RuntimeError: "
                                              r"half written"):  # fmt: skip
        resolve_controller("broken_ctrl:x")


def test_a_users_controller_gets_no_context_arguments(tmp_path, monkeypatch, fresh_registry):
    """Context arguments (the oracle's model) are for the built-in oracle only."""
    user_module(tmp_path, "peeking", "peek", context=("model",))
    monkeypatch.syspath_prepend(str(tmp_path))
    scenario = with_duration(load_scenario("any_sine"), 0.5)
    with pytest.raises(ControllerError, match=r"peek: asks for \['model'\]; context arguments "
                                              r"are for the built-in oracle only"):  # fmt: skip
        make_controller_for(scenario, "peeking:peek", build_plant(scenario))


def test_an_installed_package_registers_through_the_entry_point_group(
    tmp_path, monkeypatch, fresh_registry
):
    user_module(tmp_path, "installed_ctrl", "installed_gain")
    monkeypatch.syspath_prepend(str(tmp_path))
    point = metadata.EntryPoint("installed_gain", "installed_ctrl", ENTRY_POINT_GROUP)
    monkeypatch.setattr(controller_spec.metadata, "entry_points",
                        lambda group: [point] if group == ENTRY_POINT_GROUP else [])  # fmt: skip
    assert "installed_gain" not in controller_names()
    assert resolve_controller("installed_gain@stiff").registry_name == "installed_gain"
    assert "installed_gain" in controller_names()
    with pytest.raises(ControllerError, match=r"did you mean 'installed_gain'"):
        resolve_controller("installed_gian")


def test_name_at_preset_overrides_the_preset_argument():
    scenario = with_duration(load_scenario("paper_step1"), 0.5)
    plant = build_plant(scenario)
    by_name = make_controller_for(scenario, "asmc_pid_fat@sim", plant, preset="paper")
    assert by_name.params == make_controller_for(scenario, "asmc_pid_fat", plant, "sim").params
    record = simulate(scenario, "asmc_pid_fat@sim", progress=False)
    assert (record.controller, record.provenance["preset"]) == ("asmc_pid_fat", "sim")
