"""The one monitor loop: replay and closed loop measured the same way, values as on the tick."""

from __future__ import annotations

import numpy as np

from jacolab.kinematics.metrics import jacobian_metrics, stacked_metrics
from jacolab.robot.kinematic import KinematicArm
from jacolab.robot.sources import get_preset, resolve_urdf
from jacolab.run.monitor import Replay, monitor


def _ur5_sweep(n: int = 200) -> tuple[KinematicArm, np.ndarray]:
    preset = get_preset("ur5")
    arm = KinematicArm(resolve_urdf(preset.urdf), preset.tool_link)
    q = np.tile([preset.posture_rad.get(j, 0.0) for j in arm.joint_names], (n, 1))
    q[:, arm.joint_index(preset.elbow_joint)] = np.linspace(np.pi / 2, 0.0, n)  # to straight
    return arm, q


def test_batched_metrics_equal_the_per_tick_computation_bit_for_bit() -> None:
    arm, q = _ur5_sweep()
    with arm:
        m = monitor(arm, Replay(q), ("full", "position"), task_speed=0.1,
                    velocity_limits_rad_s=arm.limits.velocity_rad_s, rank_rtol=1e-10)
        for kind, rows in (("full", slice(0, 6)), ("position", slice(0, 3))):
            cols = m.kinds[kind]
            for k in (0, 57, len(q) - 1):  # a healthy tick, a middle one, the singular end
                arm.set_q(q[k])
                one = jacobian_metrics(arm.jacobian()[rows], task_speed=0.1,
                                       velocity_limits_rad_s=arm.limits.velocity_rad_s)
                got = cols.at(k)
                assert np.array_equal(one.sigma, got.sigma)
                assert np.array_equal(one.u_min, got.u_min)
                assert np.array_equal(one.v_min, got.v_min)
                assert (one.w, one.kappa, one.rank, one.demand_rad_s, one.saturated) == (
                    got.w, got.kappa, got.rank, got.demand_rad_s, got.saturated)
            # the decision taken on the tick (singular values only) agrees with the record's
            on_tick = m.decision_sigma[kind]
            assert np.allclose(on_tick, cols.sigma, rtol=1e-12, atol=1e-15)
    assert m.kinds["full"].rank[-1] == 5 and m.kinds["full"].rank[0] == 6


def test_a_stack_with_a_rank_loss_reports_unbounded_values_as_none() -> None:
    jac = np.stack([np.diag([1.0, 0.5]), np.diag([1.0, 0.0])])
    cols = stacked_metrics(jac, task_speed=0.1, velocity_limits_rad_s=np.ones(2))
    assert cols.kappa_or_none() == [2.0, None]
    assert cols.demand_or_none()[1] is None and cols.saturated.tolist() == [False, True]
    assert cols.at(1).joint_speed_rad_s is None


class _Recording(Replay):
    """A replay that records what the loop hands it, in order."""

    def __init__(self, q: np.ndarray) -> None:
        super().__init__(q)
        self.calls: list[tuple[str, int]] = []

    def state(self, k: int) -> np.ndarray:
        self.calls.append(("state", k))
        return super().state(k)

    def act(self, k: int, jacobian: np.ndarray) -> None:
        assert jacobian.shape == (6, self.q_rad.shape[1])
        self.calls.append(("act", k))

    def advance(self, k: int) -> None:
        self.calls.append(("advance", k))


def test_the_loop_asks_state_then_acts_then_advances_every_tick() -> None:
    arm, q = _ur5_sweep(5)
    source = _Recording(q)
    with arm:
        m = monitor(arm, source, ("full",), task_speed=0.1,
                    velocity_limits_rad_s=arm.limits.velocity_rad_s, rank_rtol=1e-10)
    assert source.calls == [(step, k) for k in range(5) for step in ("state", "act", "advance")]
    assert np.array_equal(m.q_rad, q) and m.latency_ns.shape == (5,)
