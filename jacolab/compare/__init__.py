"""Records side by side: flattening, tolerance verdicts, golden views, environment differences.

Owns what "equivalent within tolerance" means for records (and golden references) it is given.
May import ``record`` and below; never the runner, the robot or a simulator (rerunning is
``jacolab.rerun``; a contract in ``pyproject.toml``), and never rich or matplotlib (``report``).
"""
