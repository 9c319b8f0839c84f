"""Arm models: URDF sources and presets, the kinematic engine table (PyBullet, Pinocchio) and
PyBullet's physics arm.

The only package that imports ``pybullet`` or ``pinocchio``. May import ``kinematics`` and the
bottom modules.
"""
