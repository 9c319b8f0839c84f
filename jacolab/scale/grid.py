"""``--grid key=v1,v2`` / ``--grid seed=0:20``: parse, expand, resolve and hash the grid points.

A grid maps LabSpec keys to value lists; its points are the Cartesian product, the first key
varying slowest. Values parse as int, then float, else stay strings (``upper_limit``, ``full``);
``a:b`` is the integers ``a .. b-1`` and ``a:b:s`` the numbers ``a, a+s, ... < b``. Each point is
validated into a LabSpec (errors name the key) and resolved against the arm, so its config hash
(SHA-256 of the resolved spec's canonical JSON) is known before it runs: resume skips a point
whose hash matches a record already saved.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from jacolab.errors import SpecError
from jacolab.record.sweep import GridValue
from jacolab.spec.lab import LabSpec, ResolvedSpec, build_spec, load_lab, resolve_spec, robot_source

NOT_SWEPT = ("name", "robot", "urdf", "tool_link", "posture_rad", "mode", "servo", "description")
"""Keys a grid may not vary: they change which lab or robot it is, not a setting of it."""


def _value(text: str) -> GridValue:
    for cast in (int, float):
        try:
            value = cast(text)
        except ValueError:
            continue
        if isinstance(value, float) and not math.isfinite(value):
            raise SpecError(f"--grid value {text!r} is not finite.")
        return value
    return text


DEFAULT_MAX_RUNS = 1000
"""Most runs one ``jacolab sweep`` starts unless ``--max-runs`` raises it (as ticks are capped)."""


def _too_many(what: str, n: int, max_runs: int) -> SpecError:
    return SpecError(
        f"{what} gives {n:,} runs, above the cap of {max_runs:,} runs per sweep (each run is a "
        f"full lab run and a record). Narrow the grid, or raise the cap explicitly with "
        f"--max-runs {n}.")


def _range(key: str, text: str, max_runs: int = DEFAULT_MAX_RUNS) -> list[GridValue]:
    parts = text.split(":")
    bad = f"--grid {key}={text!r}: a range is a:b (integers a .. b-1) or a:b:step (step > 0)."
    if len(parts) not in (2, 3):
        raise SpecError(bad)
    try:
        ints = [int(x) for x in parts]
    except ValueError:
        ints = []
    try:
        nums = [float(x) for x in parts]
    except ValueError:
        raise SpecError(bad) from None
    step = nums[2] if len(nums) == 3 else 1.0
    if not step > 0 or not all(math.isfinite(x) for x in nums):
        raise SpecError(bad)
    values: list[GridValue]
    if ints:
        start, stop, istep = ints[0], ints[1], ints[2] if len(ints) == 3 else 1
        # counted before any value is made, in integers: len(range(...)) overflows past 2**63
        n = max(0, -((start - stop) // istep))
        if n > max_runs:
            raise _too_many(f"--grid {key}={text}", n, max_runs)
        values = list(range(start, stop, istep))
    else:
        count = math.ceil((nums[1] - nums[0]) / step - 1e-9)
        if count > max_runs:
            raise _too_many(f"--grid {key}={text}", count, max_runs)
        values = [nums[0] + i * step for i in range(max(count, 0))]
    if not values:
        raise SpecError(f"--grid {key}={text!r} is an empty range.")
    return values


def parse_grid(items: Sequence[str], max_runs: int = DEFAULT_MAX_RUNS
               ) -> dict[str, list[GridValue]]:
    """Parse ``key=v1,v2`` / ``key=a:b`` items into a grid; errors name the item and valid keys.

    A key with no values is refused; a grid of more than ``max_runs`` points is refused before
    any run starts (the message names the count and the ``--max-runs`` override)."""
    if max_runs < 1:
        raise SpecError(f"--max-runs {max_runs} is not allowed: give a whole number >= 1.")
    sweepable = [k for k in LabSpec.model_fields if k not in NOT_SWEPT]
    grid: dict[str, list[GridValue]] = {}
    if not items:
        raise SpecError("Give at least one --grid key=v1,v2 (keys: " + ", ".join(sweepable) + ").")
    for item in items:
        key, sep, rest = item.partition("=")
        key = key.strip()
        if not sep or not rest.strip():
            raise SpecError(f"--grid {item!r} is not key=v1,v2 or key=a:b.")
        if key not in sweepable:
            raise SpecError(f"--grid key {key!r} cannot be swept; valid keys: "
                            f"{', '.join(sweepable)}.")
        if key in grid:
            raise SpecError(f"--grid {key} is given twice; give all its values in one --grid.")
        if ":" in rest and "," not in rest:
            grid[key] = _range(key, rest.strip(), max_runs)
        else:
            grid[key] = [_value(v.strip()) for v in rest.split(",") if v.strip()]
            if not grid[key]:
                raise SpecError(f"--grid {item!r} lists no values; give key=v1,v2 (at least one "
                                "value) or key=a:b.")
    total = math.prod(len(v) for v in grid.values())
    if total > max_runs:
        raise _too_many("The grid " + " x ".join(f"{k} ({len(v)})" for k, v in grid.items()),
                        total, max_runs)
    return grid


def expand(grid: Mapping[str, Sequence[GridValue]]) -> list[dict[str, GridValue]]:
    """The grid's points, first key slowest."""
    keys = list(grid)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*grid.values())]


def _as_override(key: str, value: GridValue) -> Any:
    return [value] if key == "thresholds" else value


def config_hash(spec: ResolvedSpec) -> str:
    """SHA-256 of a spec's canonical JSON (sorted keys): the identity of a run's inputs."""
    text = json.dumps(spec.model_dump(mode="json"), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def grid_hash(lab: str, grid: Mapping[str, Sequence[GridValue]]) -> str:
    """SHA-256 of the lab name and the grid: names a sweep's summary folder."""
    text = json.dumps({"lab": lab, "grid": grid}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


@dataclass(frozen=True)
class GridPoint:
    """One resolved point of a grid: its index, swept values, resolved spec and config hash."""

    index: int
    params: dict[str, GridValue]
    spec: ResolvedSpec
    config_sha256: str


def resolve_grid(lab: str, grid: Mapping[str, Sequence[GridValue]]) -> list[GridPoint]:
    """Validate and resolve every point of ``grid`` on lab ``lab`` (one arm load per robot)."""
    from jacolab.robot.engines import open_model
    from jacolab.robot.sources import resolve_urdf

    base = load_lab(lab)
    if base.mode != "sweep":
        raise SpecError(f"{lab} is a {base.mode} lab; jacolab sweep runs sweep labs.")
    points = []
    arms: dict[tuple[str, str], tuple[list[str], list[float], list[float]]] = {}
    data = base.model_dump(exclude_unset=True)
    for index, params in enumerate(expand(grid)):
        overrides = {k: _as_override(k, v) for k, v in params.items()}
        where = ", ".join(f"{k}={v}" for k, v in params.items())
        spec = build_spec(data, overrides, f"lab {lab} at grid point {where}",
                          overrides_source=f"--grid {{key}} at grid point {where}")
        source = robot_source(spec)
        if source not in arms:
            with open_model("pybullet", resolve_urdf(source[0]), source[1]) as arm:
                arms[source] = (list(arm.joint_names), arm.limits.lower_rad.tolist(),
                                arm.limits.upper_rad.tolist())
        names, lo, hi = arms[source]
        try:
            resolved = resolve_spec(spec, names, lo, hi)
        except SpecError as exc:
            raise SpecError(f"Grid point {where}: {exc}") from None
        points.append(GridPoint(index, dict(params), resolved, config_hash(resolved)))
    return points


def existing_records(out: Any, lab: str) -> dict[str, str]:
    """``config hash -> record.json path`` (relative to ``out``) of the records of ``lab``."""
    from pathlib import Path

    from jacolab.record.models import RECORD_FILE
    from jacolab.spec.lab import ResolvedSpec as Spec

    found: dict[str, str] = {}
    folder = Path(out) / lab
    if not folder.is_dir():
        return found
    for path in sorted(folder.glob(f"*/{RECORD_FILE}")):
        if path.parent.name.startswith("."):
            continue
        try:
            config = json.loads(path.read_text(encoding="utf-8"))["config"]
            found.setdefault(config_hash(Spec.model_validate(config)),
                             str(path.relative_to(out)))
        except (OSError, ValueError, KeyError, TypeError):
            continue  # not a readable record: `jacolab validate` reports it; here it is not done
    return found

