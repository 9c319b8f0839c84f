"""Arm models: URDF sources and presets, the kinematic engine table (PyBullet, Pinocchio), the
closed loops' plant seam and PyBullet's physics arm, one plant.

The only package that imports ``pybullet`` or ``pinocchio``. May import ``kinematics`` and the
bottom modules.
"""
