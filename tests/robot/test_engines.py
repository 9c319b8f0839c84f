"""The engine table: one factory gives every kinematic model, and nothing else constructs one."""

from __future__ import annotations

import ast
from pathlib import Path
from typing import get_args

import numpy as np
import pytest

import jacolab
from jacolab.errors import SpecError
from jacolab.robot.engines import ENGINES, MODEL_CLASSES, KinematicModel, open_model
from jacolab.robot.sources import PRESETS, resolve_urdf
from jacolab.spec.choices import EngineName

PACKAGE = Path(jacolab.__file__).parent


def test_both_engines_give_the_same_ur5_jacobians() -> None:
    preset = PRESETS["ur5"]
    urdf = resolve_urdf(preset.urdf)
    with open_model("pybullet", urdf, preset.tool_link) as pb, \
            open_model("pinocchio", urdf, preset.tool_link) as pin:
        models: list[KinematicModel] = [pb, pin]
        assert pb.joint_names == pin.joint_names
        assert pb.dof == pin.dof == 6
        rng = np.random.default_rng(17)
        for q in rng.uniform(-np.pi, np.pi, size=(8, 6)):
            for model in models:
                model.set_q(q)
            np.testing.assert_allclose(pin.jacobian(), pb.jacobian(), rtol=0, atol=1e-12)


def test_an_unknown_engine_is_a_spec_error_naming_the_engines() -> None:
    preset = PRESETS["ur5"]
    with pytest.raises(SpecError) as caught:
        open_model("mujoco-someday", resolve_urdf(preset.urdf), preset.tool_link)
    message = str(caught.value)
    assert "'mujoco-someday'" in message and "\n" not in message
    for name in ENGINES:
        assert repr(name) in message


def test_the_spec_offers_exactly_the_registered_engines() -> None:
    assert set(get_args(EngineName)) == set(ENGINES)


def _constructions(path: Path) -> list[tuple[int, str]]:
    """``(line, class name)`` of every call of a model class by name in one module."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call):
            func = node.func
            name = func.id if isinstance(func, ast.Name) else (
                func.attr if isinstance(func, ast.Attribute) else None)
            if name in MODEL_CLASSES:
                found.append((node.lineno, name))
    return found


def test_no_module_outside_robot_constructs_a_model_class() -> None:
    assert {"KinematicArm", "PinocchioArm", "PinocchioJacobian"} <= MODEL_CLASSES
    offenders = [
        f"{path.relative_to(PACKAGE.parent)}:{line} {name}(...)"
        for path in sorted(PACKAGE.rglob("*.py"))
        if path.parent.name != "robot"
        for line, name in _constructions(path)
    ]
    assert offenders == [], "use jacolab.robot.engines.open_model instead"


def test_the_guard_sees_a_direct_construction(tmp_path: Path) -> None:
    module = tmp_path / "bad.py"
    module.write_text("from jacolab.robot import kinematic\n"
                      "arm = kinematic.KinematicArm(path, 'tool0')\n", encoding="utf-8")
    assert _constructions(module) == [(2, "KinematicArm")]
