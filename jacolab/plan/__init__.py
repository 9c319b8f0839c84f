"""Joint-space motion planning with OMPL, plain and manipulability-aware (``jacolab plan``).

Owns: the singularity evaluator the planner's cost, the path profile and the Gymnasium
environment share (:mod:`~jacolab.plan.evaluator`), the OMPL problem and its two objectives
(:mod:`~jacolab.plan.planner`), the dense profile of a planned path
(:mod:`~jacolab.plan.profile`), and the ``plan`` lab mode (:mod:`~jacolab.plan.mode`).
May import ``run``, ``record``, ``spec``, ``robot`` and ``kinematics``; only ``cli``, ``api``,
``envs`` and ``rerun`` (``jacolab reproduce`` of a plan record) import it. OMPL (the ``plan``
extra) is imported only when a plan is made.
"""
