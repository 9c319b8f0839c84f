"""jacolab/ManipReach-v0: registered on import, passes Gymnasium's env checker, seeded."""

from __future__ import annotations

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")


def test_manip_reach_registers_and_passes_check_env() -> None:
    from gymnasium.utils.env_checker import check_env

    import jacolab.envs  # noqa: F401

    env = gym.make("jacolab/ManipReach-v0")
    check_env(env.unwrapped, skip_render_check=True)
    a, _ = env.reset(seed=7)
    b, _ = env.reset(seed=7)
    np.testing.assert_array_equal(a, b)
    n = env.unwrapped.evaluator.dof
    assert a.shape == (2 * n + 1,) and a[-1] > 0  # q, goal, sigma_min
    assert env.action_space.high[0] == pytest.approx(3.15)  # the UR5's URDF velocity limit
    steps = 0
    truncated = terminated = False
    while not (terminated or truncated):
        _, _, terminated, truncated, _ = env.step(np.zeros(n, dtype=np.float32))
        steps += 1
    assert steps == 200 and truncated  # bounded episodes
    env.close()


def test_the_env_uses_the_planners_evaluator() -> None:
    from jacolab.envs.reach import ManipReach
    from jacolab.plan.evaluator import SingularityEvaluator

    env = ManipReach("panda")
    assert isinstance(env.evaluator, SingularityEvaluator)
    obs, _info = env.reset(seed=0)
    m = env.evaluator.metrics(env.q[None])
    assert obs[-1] == pytest.approx(m.sigma_min["full"][0], rel=1e-6)
    env.close()
