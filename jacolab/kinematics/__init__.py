"""Pure numpy kinematics: SVD metrics, task-row selections, closed forms, SO(3).

Imports nothing of jacolab but the bottom modules, and no simulator.
"""
