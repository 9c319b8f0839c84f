"""Schema evolution of EvidenceRecords: a registry of one-step migrations on the raw JSON.

A record carries ``schema_version``. When the schema changes in a way an older file cannot
satisfy (a field renamed, a required field added, a unit changed), bump
:data:`jacolab.record.models.SCHEMA_VERSION` to ``N`` and register the step ``N-1 -> N``::

    @register(from_version=1, summary="Latency moved from ms to s", changed=("latency",))
    def _v1_to_v2(data: dict) -> dict:
        ...
        return data

Loading a version-``k`` record then applies the steps ``k -> k+1 -> ... -> N`` in order. The
``changed`` paths (dotted prefixes of flattened column names, see :mod:`jacolab.compare.flatten`;
``*`` inside brackets stands for any part of an element's name,
``events[*].elbow_deg_interpolated``)
say which values a migration rewrote or synthesised: ``jacolab compare`` marks those columns
"not comparable" between records of different source versions instead of comparing numbers
that were never measured. A record newer than this jacolab, or one with no migration path,
fails with a message naming both versions.

This module works on plain dicts and imports no model, so :mod:`jacolab.record.models` can use it.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from jacolab.errors import RecordError, SchemaVersionError

MigrationFunc = Callable[[dict[str, Any]], dict[str, Any]]


@dataclass(frozen=True)
class Migration:
    """One step ``from_version -> from_version + 1`` of the record JSON."""

    from_version: int
    summary: str
    changed: tuple[str, ...]
    apply: MigrationFunc

    @property
    def to_version(self) -> int:
        """The version this step produces."""
        return self.from_version + 1


MIGRATIONS: dict[int, Migration] = {}
"""Registered steps, keyed by the version they upgrade from."""


def register(
    from_version: int, summary: str, changed: tuple[str, ...] = ()
) -> Callable[[MigrationFunc], MigrationFunc]:
    """Decorator: register ``func`` as the migration ``from_version -> from_version + 1``."""

    def decorate(func: MigrationFunc) -> MigrationFunc:
        if from_version in MIGRATIONS:
            raise ValueError(f"a migration from schema version {from_version} already exists")
        MIGRATIONS[from_version] = Migration(from_version, summary, tuple(changed), func)
        return func

    return decorate


def oldest_readable(current: int, registry: dict[int, Migration] | None = None) -> int:
    """The oldest schema version that an unbroken chain of migrations lifts to ``current``."""
    steps = MIGRATIONS if registry is None else registry
    version = current
    while version - 1 in steps:
        version -= 1
    return version


def source_version(data: dict[str, Any], source: str) -> int:
    """The ``schema_version`` of raw record JSON, or a RecordError naming the file and field."""
    version = data.get("schema_version")
    if isinstance(version, bool) or not isinstance(version, int):
        raise RecordError(
            f"{source}: field 'schema_version' is missing or not an integer (got {version!r})."
        )
    return version


def migrate(
    data: dict[str, Any],
    source: str,
    current: int,
    registry: dict[int, Migration] | None = None,
) -> tuple[dict[str, Any], list[Migration]]:
    """Upgrade raw record JSON to ``current``; return it and the steps applied.

    Raises :class:`SchemaVersionError` for a record newer than ``current`` or one older than
    the oldest version with a migration path, naming both versions; a step that fails on
    malformed input raises :class:`RecordError` naming the step.
    """
    steps = MIGRATIONS if registry is None else registry
    version = source_version(data, source)
    if version > current:
        raise SchemaVersionError(
            f"{source} has schema_version {version}, newer than this jacolab reads "
            f"({current}). Upgrade jacolab to read it."
        )
    oldest = oldest_readable(current, steps)
    if version < oldest:
        span = f"version {current}" if oldest == current else f"versions {oldest} to {current}"
        raise SchemaVersionError(
            f"{source} has schema_version {version}; this jacolab reads {span} and has no "
            f"migration from {version} to {version + 1}."
        )
    applied: list[Migration] = []
    if version == current:
        return data, applied
    data = copy.deepcopy(data)
    while version < current:
        step = steps[version]
        try:
            data = step.apply(data)
        except (KeyError, TypeError, ValueError, IndexError) as exc:
            raise RecordError(
                f"{source}: migrating schema_version {version} -> {step.to_version} "
                f"({step.summary}) failed: {type(exc).__name__}: {exc}."
            ) from None
        version = step.to_version
        data["schema_version"] = version
        applied.append(step)
    return data, applied


@register(
    from_version=1,
    summary="schema v2 added sub-tick crossing angles, the refined minimum, the velocity-limit "
    "source, the servo stop mode and the 'rank lost between ticks' label, and picks a servo "
    "run's near-singular ellipse over the whole run; a v1 record holds none of them",
    changed=(
        "robot.velocity_limit_source",
        "robot.velocity_limit_note",
        "metrics.definitions",
        "events[*].t_s_interpolated",
        "events[*].elbow_deg_interpolated",
        "outcomes[*].first_down_elbow_deg_interpolated",
        "summary[*].refined",
        "config.servo.stop",
        "config.servo.stop_ramp_s",
        "servo.outcome.safety_stop",
        "ellipses[near-singular*]",
        "servo.ellipses[near-singular*]",
        "failures[#]",
        "failures[*rank_deficient_between_ticks*]",
        "failures[*safety_stop*].message",
    ),
)
def _v1_to_v2(data: dict[str, Any]) -> dict[str, Any]:
    """v1 -> v2: say what a v1 run did where v2 made it a setting.

    The new result fields of v2 are optional and stay null (absent) in a migrated record: they
    were never measured, and :mod:`jacolab.compare.pair` marks them *not comparable* rather than
    different. A v1 servo run halted every joint on its own at a safety stop, so its
    ``config.servo.stop`` is ``"per-joint"`` (v2's default is ``"coordinated"``): reproducing a
    v1 record reruns what it ran. A v1 lab could not give velocity limits, so
    ``robot.velocity_limit_source`` is ``"urdf"`` (the model's default).
    """
    servo = data.get("config", {}).get("servo")
    if isinstance(servo, dict):
        servo.setdefault("stop", "per-joint")
    return data


@register(
    from_version=2,
    summary="schema v3 added where a record was computed (CPU model and vector extensions, "
    "numpy's BLAS library, version and OpenBLAS kernel, Pinocchio's version) and the measured "
    "value and quantity of each failure label; a v2 record holds none of them",
    changed=(
        "provenance.pinocchio",
        "provenance.cpu_model",
        "provenance.cpu_features",
        "provenance.blas",
        "provenance.blas_version",
        "provenance.blas_kernel",
        "failures[*].value",
        "failures[*].quantity",
    ),
)
def _v2_to_v3(data: dict[str, Any]) -> dict[str, Any]:
    """v2 -> v3: nothing to rewrite.

    Every field v3 added is optional and stays null (absent) in a migrated record: a v2 run
    never recorded its machine, and its labels' figures are only in their message text (never
    parsed back). :mod:`jacolab.compare.pair` marks those columns *not comparable* between a
    v2 and a v3 record rather than different.
    """
    return data


@register(
    from_version=3,
    summary="schema v4 states each record's kind ('sweep', 'motion', 'servo'); a v3 record's "
    "kind is read off the sections it has",
    changed=("kind",),
)
def _v3_to_v4(data: dict[str, Any]) -> dict[str, Any]:
    """v3 -> v4: the explicit ``kind``. A v3 record with a ``servo`` section is a closed loop,
    one with a ``motion`` section a monitored recording, any other a scripted sweep. The only
    place that still reads a record's kind off its sections."""
    if "kind" not in data:
        if data.get("servo") is not None:
            data["kind"] = "servo"
        elif data.get("motion") is not None:
            data["kind"] = "motion"
        else:
            data["kind"] = "sweep"
    return data


@register(
    from_version=4,
    summary="schema v5 refines every dip of sigma_min (summary[kind].minima, each with the tick "
    "its search started from and the rank sampled there) and labels each rank loss, states a "
    "preset's full extension and its rank-loss condition (full_extension), and says whose "
    "command the demand and saturation are (an undamped J^+ one's); a v4 record holds only "
    "the deepest refined minimum",
    changed=(
        "summary[*].refined.tick",
        "summary[*].refined.sampled_sigma_min",
        "summary[*].refined.sampled_rank",
        "summary[*].minima",
        "full_extension",
        "failures[#]",
        "failures[*rank_deficient*]",
        "metrics.definitions",
    ),
)
def _v4_to_v5(data: dict[str, Any]) -> dict[str, Any]:
    """v4 -> v5: nothing to rewrite. The fields v5 added are optional and stay empty or null in
    a migrated record (a v4 run refined only its deepest minimum and stated no full extension);
    :mod:`jacolab.compare.pair` marks them *not comparable* between a v4 and a v5 record."""
    return data
