"""The run's figures: which ones a record gets, in what order, at what drawing cost.

Every figure is drawn from an EvidenceRecord alone (matplotlib's object API, no pyplot): each
``draw_*`` function takes a record and returns a :class:`~matplotlib.figure.Figure` (tests
inspect its artists), each ``plot_*`` writer saves one to a folder and returns its
:class:`~jacolab.record.models.Artifact` entry (relative path and SHA-256). Nothing is recomputed
from the simulator: a plot shows exactly what the record holds. One module per figure
(:mod:`~jacolab.report.sigma_w_plot`, :mod:`~jacolab.report.kappa_plot`,
:mod:`~jacolab.report.kinds_overlay_plot`, :mod:`~jacolab.report.ellipse_plot`, and the servo
figures of :mod:`~jacolab.report.servo_plots`), sharing :mod:`~jacolab.report.figure_style` and
:mod:`~jacolab.report.sweep_axes`.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from jacolab.record.models import Artifact, EvidenceRecord, ServoRecord
from jacolab.record.plan import PlanRecord
from jacolab.report.ellipse_plot import plot_ellipses
from jacolab.report.kappa_plot import plot_kappa
from jacolab.report.kinds_overlay_plot import plot_kinds_overlay
from jacolab.report.plan_plot import plot_plan
from jacolab.report.servo_plots import write_servo_plots
from jacolab.report.sigma_w_plot import plot_sigma_w

PlotJob = Callable[[EvidenceRecord, Path], list[Artifact]]
"""Writes one or more figures of a record into a folder; returns their artifact entries."""


def _one(plot: Callable[[EvidenceRecord, Path], Artifact]) -> PlotJob:
    return lambda record, folder: [plot(record, folder)]


KIND_FIGURES: list[tuple[type[EvidenceRecord], PlotJob, float]] = [
    (ServoRecord, write_servo_plots, 12.0),
    (PlanRecord, _one(plot_plan), 3.0),
]
"""The figures a record kind adds to every record's: (record model, writer, drawing cost)."""


def plot_jobs(record: EvidenceRecord) -> list[tuple[PlotJob, float]]:
    """The figure writers :func:`write_plots` runs for ``record``, in order, each with its
    rough drawing cost (CPU time in units of about 0.1 s, measured on lab-ur5 and
    lab-ur5-wrist-servo; the five servo figures are one writer), which
    :mod:`jacolab.report.plot_worker` uses to share them between two processes."""
    jobs: list[tuple[PlotJob, float]] = [(_one(plot_sigma_w), 2.0), (_one(plot_kappa), 1.0)]
    if len(record.traces.kinds) > 1:
        jobs.append((_one(plot_kinds_overlay), 1.5))
    if record.ellipses:
        jobs.append((_one(plot_ellipses), 4.5))
    for kind, job, cost in KIND_FIGURES:
        if isinstance(record, kind):
            jobs.append((job, cost))
    return jobs


def write_plots(record: EvidenceRecord, folder: Path) -> list[Artifact]:
    """Write every figure the record supports into ``folder``; return their artifact entries."""
    return [artifact for job, _ in plot_jobs(record) for artifact in job(record, folder)]
