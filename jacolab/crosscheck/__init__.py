"""Keeping the numbers honest: PyBullet vs finite differences vs Pinocchio vs closed forms.

Owns: the posture panel, tolerances with their reasons, the frame-mistake diagnosis and the
planar worked example. May import ``record`` (section models), ``spec``, ``robot``,
``kinematics``.
"""
