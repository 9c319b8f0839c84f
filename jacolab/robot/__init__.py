"""Arm models: URDF sources and presets, PyBullet kinematic and physics arms, Pinocchio model.

The only package that imports ``pybullet`` or ``pinocchio``. May import ``kinematics`` and the
bottom modules.
"""
