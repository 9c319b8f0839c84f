"""Closed-loop Cartesian velocity control: controllers, the closed-loop motion source, analysis.

Owns: the pure controller functions (pinv, DLS, adaptive DLS, MoveIt-style scaling), the
physics-stepped motion source with its safety monitor, and the servo section of a record. May
import ``crosscheck``, ``record``, ``spec``, ``robot``, ``kinematics``; never ``run`` or above.
"""
