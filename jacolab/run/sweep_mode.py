"""The sweep mode: a scripted elbow sweep of one arm, monitored tick by tick.

``mode = "sweep"`` labs (the default): the elbow joint moves from ``elbow_from_deg`` to
``elbow_to_deg`` along the lab's profile while every other joint holds the posture; the monitor
loop takes the Jacobian (PyBullet, or ``engine = "pinocchio"``), its SVD and every metric at each
tick. Registered in :data:`jacolab.run.modes.MODES` when imported.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from jacolab.errors import SpecError
from jacolab.record.models import FailureLabel, finite_or_none
from jacolab.robot.engines import engine
from jacolab.robot.kinematic import KinematicArm
from jacolab.run.assemble import (
    latency_summary,
    threshold_sections,
    use_lab_velocity_limits,
    velocity_ellipses,
)
from jacolab.run.custom_arm import straight_elbow_findings, straight_elbow_setup
from jacolab.run.events import kind_failures
from jacolab.run.modes import MONITOR_FIGURES, LabSession, Measured, engine_model, register_mode
from jacolab.run.monitor import LOOP_NOTE, run_sweep
from jacolab.run.sweep import sweep_positions
from jacolab.run.task_rows import check_rows_spec, select_rows
from jacolab.spec.lab import LabSpec, ResolvedSpec, resolve_spec


def _limit_failure(spec: ResolvedSpec, arm: KinematicArm) -> list[FailureLabel]:
    """planning: the joint limit keeps the elbow from reaching full extension."""
    e = arm.joint_index(spec.elbow_joint)
    lo, hi = (math.degrees(x) for x in (arm.limits.lower_rad[e], arm.limits.upper_rad[e]))
    straight = spec.straight_elbow_deg
    if lo < hi and not lo <= straight <= hi:
        end = spec.elbow_to_deg
        return [FailureLabel(
            category="planning", code="joint_limit_before_straight",
            tick=None,
            message=f"{spec.elbow_joint}'s URDF limits [{lo:.4g}, {hi:.4g}] deg exclude the "
            f"straight elbow ({straight:g} deg): the sweep ends at {end:.4g} deg, "
            f"{abs(straight - end):.3g} deg short of it. Where the arm actually loses rank "
            "along the way is in the sigma_min trace and events, not at the straight angle.",
            value=finite_or_none(abs(straight - end)), quantity="elbow_gap_deg",
        )]
    return []


class SweepMode:
    """A scripted elbow sweep (:mod:`jacolab.run.sweep`) through the one monitor loop."""

    name: str = "sweep"
    record_kind: str = "sweep"
    spec_section: str | None = None
    record_sections: tuple[str, ...] = ()
    figures: tuple[str, ...] = MONITOR_FIGURES

    def check(self, spec: LabSpec, options: Mapping[str, Any]) -> None:
        """A sweep takes no mode options."""
        if options:
            raise SpecError(f"A sweep lab takes no {', '.join(sorted(options))} options; "
                            f"{spec.name} is a sweep lab.")

    def measure(self, session: LabSession) -> Measured:
        """Sweep the elbow on the arm (or the engine's model of it) and measure every tick."""
        arm = session.arm
        spec, straight = straight_elbow_setup(session.spec, arm)  # custom arms: on the model
        resolved = resolve_spec(spec, arm.joint_names, arm.limits.lower_rad.tolist(),
                                arm.limits.upper_rad.tolist(), session.posture)
        check_rows_spec(resolved)
        use_lab_velocity_limits(resolved, arm)
        t_s, q_rad = sweep_positions(resolved, arm.joint_names)
        with engine_model(spec.engine, arm) as monitored:
            monitored.limits = arm.limits  # the lab's cited velocity limits, on either engine
            sweep = run_sweep(monitored, q_rad, spec.kinds, task_speed=spec.task_speed_mps,
                              rank_rtol=spec.rank_rtol, progress=session.progress,
                              characteristic_length_m=spec.characteristic_length_m,
                              helper=session.helper if monitored is arm else None)
        select_rows(sweep, resolved, arm)  # --rows: the selected rows' metrics
        elbow_deg = session.elbow_deg(resolved, q_rad)
        failures = _limit_failure(resolved, arm)
        for kind in resolved.kinds:
            failures += kind_failures(kind, sweep.kinds[kind], arm.joint_names,
                                      arm.limits.velocity_rad_s, resolved.task_speed_mps,
                                      elbow_deg, resolved.rows)
        call = engine(spec.engine).jacobian_call
        latency = latency_summary(
            sweep.latency_ns, resolved.latency_budget_s,
            f"set arm state + {call} + singular values of {' and '.join(resolved.kinds)}; "
            f"{LOOP_NOTE}",
        )
        crossings = threshold_sections(resolved, sweep.kinds, t_s, elbow_deg)
        e = arm.joint_index(resolved.elbow_joint)
        failures += straight_elbow_findings(
            straight, resolved, crossings[0], (resolved.elbow_from_deg, resolved.elbow_to_deg),
            (math.degrees(arm.limits.lower_rad[e]), math.degrees(arm.limits.upper_rad[e])))
        return Measured(
            spec=resolved, t_s=t_s, q_rad=q_rad, metrics=sweep.kinds, crossings=crossings,
            latency=latency,
            ellipses=velocity_ellipses(sweep, elbow_deg, resolved.kinds[0],
                                       "healthy (start of sweep)"),
            failures=failures, jacobians=sweep.jacobians, rows=resolved.rows,
            straight_elbow=straight,
            model=None if monitored is arm else monitored, model_name=call)


register_mode(SweepMode())
