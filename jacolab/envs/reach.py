"""``jacolab/ManipReach-v0``: reach a joint-space goal while keeping away from singularities.

* **action**: joint velocities (rad/s), one per arm joint, each within the URDF velocity limit
  ``[-v_j, v_j]`` (``v_j`` 1 rad/s where the URDF states none); the arm integrates
  ``q += dt * action`` and is clipped to the joint limits (the planner's bounds);
* **observation**: ``[q (n), goal (n), sigma_min]``: joint angles (rad), the goal (rad) and the
  full Jacobian's smallest singular value at ``q``, from the planner's own evaluator
  (:class:`~jacolab.plan.evaluator.SingularityEvaluator`, Pinocchio);
* **reward**: ``-|goal - q| + manip_weight * min(w / w_ref, 1)`` per step, plus
  ``reach_bonus`` on reaching the goal (``|goal - q| < goal_tol_rad``), which ends the episode;
* **reset**: start and goal drawn uniformly inside the limits from the reset's seed
  (``reset(seed=...)``); episodes are truncated after ``max_steps`` (the registered
  ``max_episode_steps`` is 200 too).
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from jacolab.plan.evaluator import SingularityEvaluator
from jacolab.robot.sources import get_preset, resolve_urdf

FloatArray = NDArray[np.float64]


class ManipReach(gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    """The module docstring's environment on a preset arm (``robot``: ur5, kuka, panda)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (Gymnasium's attribute)

    def __init__(self, robot: str = "ur5", *, dt_s: float = 0.05, max_steps: int = 200,
                 goal_tol_rad: float = 0.05, manip_weight: float = 0.5,
                 reach_bonus: float = 10.0) -> None:
        preset = get_preset(robot)
        self.evaluator = SingularityEvaluator(resolve_urdf(preset.urdf), preset.tool_link)
        model = self.evaluator.model
        n = self.evaluator.dof
        self.lower = self.evaluator.lower_rad.astype(np.float64)
        self.upper = self.evaluator.upper_rad.astype(np.float64)
        vel = model.limits.velocity_rad_s
        self.v_max = np.where(np.isfinite(vel), vel, 1.0).astype(np.float32)
        self.dt_s, self.max_steps = dt_s, max_steps
        self.goal_tol_rad, self.manip_weight, self.reach_bonus = (goal_tol_rad, manip_weight,
                                                                  reach_bonus)
        self.action_space = spaces.Box(-self.v_max, self.v_max, dtype=np.float32)
        big = np.float32(1e3)
        low = np.concatenate([self.lower, self.lower, [0.0]]).astype(np.float32)
        high = np.concatenate([self.upper, self.upper, [big]]).astype(np.float32)
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.q = np.zeros(n)
        self.goal = np.zeros(n)
        self.steps = 0

    def _obs(self) -> tuple[NDArray[np.float32], float, float]:
        m = self.evaluator.metrics(self.q[None])
        sigma_min, w = float(m.sigma_min["full"][0]), float(m.w["full"][0])
        obs = np.concatenate([self.q, self.goal, [sigma_min]]).astype(np.float32)
        return obs, sigma_min, w

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Draw start and goal inside the limits from the seed; return the first observation."""
        super().reset(seed=seed)
        self.q = self.np_random.uniform(self.lower, self.upper)
        self.goal = self.np_random.uniform(self.lower, self.upper)
        self.steps = 0
        obs, sigma_min, w = self._obs()
        return obs, {"sigma_min": sigma_min, "w": w}

    def step(self, action: NDArray[np.float32]
             ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        """Integrate the joint velocities for ``dt_s``; reward and termination as documented."""
        a = np.clip(np.asarray(action, dtype=np.float64), -self.v_max, self.v_max)
        self.q = np.clip(self.q + self.dt_s * a, self.lower, self.upper)
        self.steps += 1
        obs, sigma_min, w = self._obs()
        distance = float(np.linalg.norm(self.goal - self.q))
        reached = distance < self.goal_tol_rad
        reward = -distance + self.manip_weight * min(w / self.evaluator.w_ref, 1.0)
        if reached:
            reward += self.reach_bonus
        truncated = self.steps >= self.max_steps and not reached
        return obs, float(reward), bool(reached), bool(truncated), {
            "sigma_min": sigma_min, "w": w, "distance_rad": distance}

    def close(self) -> None:
        """Release the evaluator's model."""
        self.evaluator.close()
