"""Gymnasium environments on jacolab's arms; importing this package registers them.

``import jacolab.envs`` then ``gymnasium.make("jacolab/ManipReach-v0")`` (or
``gymnasium.make("jacolab.envs:jacolab/ManipReach-v0")`` without the import):
:class:`~jacolab.envs.reach.ManipReach`. Needs the ``plan`` extra (``gymnasium``).
May import ``plan`` (its evaluator) and below; only ``cli`` and ``api`` import it.
"""

from __future__ import annotations

from jacolab.plan.extra import require

_gym = require("gymnasium", "jacolab.envs (Gymnasium)")

if "jacolab/ManipReach-v0" not in _gym.registry:
    _gym.register(id="jacolab/ManipReach-v0", entry_point="jacolab.envs.reach:ManipReach",
                  max_episode_steps=200)
