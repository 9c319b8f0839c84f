"""lab-panda-mujoco-servo: the Panda's elbow through full extension in MuJoCo physics.

pinv faults (or exceeds a limit); dls-adaptive passes below its sigma_min margin within every
limit; sigma_min recomputed by Pinocchio from the record's joint trace agrees with the record.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from jacolab.errors import MissingExtraError, SpecError
from jacolab.record.models import EvidenceRecord
from jacolab.robot.engines import open_model
from jacolab.robot.mujoco_model import mujoco_version
from jacolab.robot.sources import resolve_urdf
from jacolab.run.lab import run_lab
from jacolab.spec.lab import load_lab

LAB = "lab-panda-mujoco-servo"


@pytest.fixture(scope="module")
def pinv() -> EvidenceRecord:
    return run_lab(LAB, out=None, servo={"controller": "pinv"})


@pytest.fixture(scope="module")
def adaptive() -> EvidenceRecord:
    return run_lab(LAB, out=None, servo={"controller": "dls-adaptive"})


def test_the_record_names_mujoco_and_its_version(adaptive: EvidenceRecord) -> None:
    servo = adaptive.servo
    assert servo.physics.startswith(f"MuJoCo {mujoco_version()} ")
    assert "implicitfast" in servo.physics and "gravcomp" in servo.physics
    assert "MuJoCo" in servo.convention_note
    assert adaptive.config.engine == "mujoco" and adaptive.config.servo.physics == "mujoco"
    assert adaptive.summary[0].refined is not None
    assert adaptive.summary[0].refined.model == "MuJoCo mj_jacSite (engine mujoco)"


def test_pinv_faults_or_exceeds_a_velocity_limit(pinv: EvidenceRecord) -> None:
    outcome = pinv.servo.outcome
    assert outcome.faulted or outcome.peak_command_ratio > 1.0
    assert outcome.faulted  # measured: safety stop at tick 655, joint 4 at -34.3 deg
    assert outcome.peak_command_ratio > 1.0
    codes = {f.code for f in pinv.failures}
    assert {"joint_speed_saturated", "safety_stop"} <= codes


def test_dls_adaptive_passes_below_its_margin_within_every_limit(
        adaptive: EvidenceRecord) -> None:
    outcome = adaptive.servo.outcome
    margin = adaptive.config.servo.margin
    assert not outcome.faulted
    assert outcome.fallback_tick is not None
    assert outcome.min_sigma_min < margin  # measured 6.9e-3 below the 0.05 margin
    assert outcome.peak_command_ratio <= 1.0 and outcome.saturated_ticks == 0
    assert outcome.peak_joint_speed_ratio <= 1.0
    # the elbow went past -30 deg toward full extension at -26.757 deg
    assert outcome.final_elbow_deg > -30.0


@pytest.mark.parametrize("which", ["pinv", "adaptive"])
def test_sigma_min_recomputed_by_pinocchio_from_the_joint_trace_agrees(
        which: str, request: pytest.FixtureRequest) -> None:
    record: EvidenceRecord = request.getfixturevalue(which)
    q = np.array(record.traces.q_rad)
    urdf = resolve_urdf(record.robot.urdf_source)
    with open_model("pinocchio", urdf, record.robot.tool_link) as pin:
        assert pin.joint_names == record.robot.joint_names
        sigma = np.array([np.linalg.svd(j, compute_uv=False)[-1] for j in pin.jacobians(q)])
    recorded = np.array(record.traces.kinds["full"].sigma_min)
    scale = np.array([s[0] for s in record.traces.kinds["full"].sigma])
    # SVD backward error ~ eps * sigma_max (FACTS.md), Jacobians agree to ~1e-15
    assert np.max(np.abs(sigma - recorded) / scale) < 1e-12


def test_the_crosscheck_compares_mujoco_with_pinocchio(adaptive: EvidenceRecord) -> None:
    pair = next(p for p in adaptive.crosscheck.pairs if p.pair == "mujoco vs pinocchio")
    assert pair.agree and max(pair.max_abs_linear or 1, pair.max_abs_angular or 1) < 1e-12
    assert "mujoco" in {m.name for m in adaptive.crosscheck.methods}


def test_the_perturbations_of_the_pybullet_servo_labs_apply() -> None:
    record = run_lab(LAB, out=None, duration_s=0.2, servo={
        "controller": "dls-adaptive",
        "perturb": {"encoder_noise_rad": 0.001, "latency_ticks": 3, "velocity_limit_scale": 0.5}})
    assert "noise std 0.001 rad" in record.servo.measurement
    assert "tick k - 3" in record.servo.measurement
    np.testing.assert_allclose(record.servo.velocity_limit_rad_s,
                               np.array(record.robot.velocity_limit_rad_s) * 0.5)


def test_an_engine_that_is_not_the_physics_is_refused() -> None:
    spec = load_lab(LAB).model_copy(update={"engine": "pybullet"})
    with pytest.raises(SpecError) as caught:
        run_lab(spec, out=None)
    assert "engine = 'mujoco'" in str(caught.value) or "'mujoco'" in str(caught.value)


def test_without_mujoco_the_message_names_the_live_extra(
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)  # import mujoco raises ImportError
    with pytest.raises(MissingExtraError) as caught:
        run_lab(LAB, out=None, duration_s=0.01)
    message = str(caught.value)
    assert "pip install 'jacolab[live]'" in message and "\n" not in message
    assert caught.value.exit_code == 2
