"""The scripted elbow sweep: joint positions per control tick, pure numpy.

Tick ``k`` is at ``t_k = k / rate_hz`` for ``k = 0 .. round(duration_s * rate_hz)``, so both ends
of the sweep are ticks. The elbow follows ``elbow(t) = from + (to - from) * s(t / duration)`` with
the profile ``s`` named in the spec; every other arm joint holds its posture.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from jacolab.spec.lab import ResolvedSpec, SpecBase

FloatArray = NDArray[np.float64]


def profile_fraction(profile: str, x: FloatArray) -> FloatArray:
    """Return ``s(x)`` for ``x`` in [0, 1]: the fraction of the sweep done at time fraction x.

    ``cosine``: ``(1 - cos(pi x)) / 2``, zero speed at both ends (slow near the singularity);
    ``linear``: ``x``; ``ease-out``: ``sin(pi x / 2)``, full speed at the start, zero at the end.
    """
    if profile == "cosine":
        return (1.0 - np.cos(np.pi * x)) / 2.0
    if profile == "linear":
        return np.array(x, dtype=np.float64)
    if profile == "ease-out":
        return np.sin(np.pi * x / 2.0)
    raise ValueError(f"unknown profile {profile!r}")


def sweep_times(spec: SpecBase) -> FloatArray:
    """Tick times (s): ``k / rate_hz`` for every tick, the last one exactly ``duration_s``."""
    n = spec.n_ticks - 1
    t = np.arange(n + 1, dtype=np.float64) / spec.rate_hz
    t[-1] = spec.duration_s if math.isclose(n / spec.rate_hz, spec.duration_s) else t[-1]
    return t


def sweep_positions(
    spec: ResolvedSpec, joint_names: list[str]
) -> tuple[FloatArray, FloatArray]:
    """Return ``(t_s, q_rad)`` of the sweep of a resolved spec; ``q_rad`` is ticks x joints."""
    t = sweep_times(spec)
    x = np.clip(t / t[-1], 0.0, 1.0)
    start, end = math.radians(spec.elbow_from_deg), math.radians(spec.elbow_to_deg)
    elbow = start + (end - start) * profile_fraction(spec.profile, x)
    elbow[-1] = end
    q = np.empty((t.shape[0], len(joint_names)), dtype=np.float64)
    for i, name in enumerate(joint_names):
        q[:, i] = elbow if name == spec.elbow_joint else spec.posture_rad[name]
    return t, q
