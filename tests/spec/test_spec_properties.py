"""Lab specs: whatever parses either runs or fails with a JacolabError (hypothesis).

Lab files are generated as TOML text from the lab-planar keys with random values (good, bad,
wrong type, unknown keys), kept to tiny runs (at most 100 control ticks) so the property stays
cheap. A spec that parses is run (not saved); the only allowed failure is a JacolabError.
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path
from typing import Any

from hypothesis import event, given, settings
from hypothesis import strategies as st

from jacolab.errors import JacolabError


def mostly(good: st.SearchStrategy[Any], bad: st.SearchStrategy[Any]) -> st.SearchStrategy[Any]:
    """``good`` about 4 times in 5, ``bad`` otherwise."""
    return st.integers(0, 4).flatmap(lambda i: bad if i == 0 else good)


angle = mostly(st.floats(-400, 400), st.sampled_from([math.nan, math.inf, -1e300]))
tick_safe = st.fixed_dictionaries({
    "duration_s": mostly(st.floats(1e-3, 0.05), st.sampled_from([0.0, -1.0, math.nan])),
    "rate_hz": mostly(st.floats(1.0, 2000.0), st.sampled_from([0.0, -5.0, math.inf])),
})
optional = {
    "elbow_from_deg": angle,
    "elbow_to_deg": mostly(angle, st.sampled_from(["upper_limit", "lower_limit", "x"])),
    "profile": mostly(st.sampled_from(["cosine", "linear", "ease-out"]),
                      st.sampled_from(["quadratic", ""])),
    "jacobian": mostly(st.sampled_from(["full", "position", "both"]), st.just("none")),
    "thresholds": mostly(st.lists(st.floats(1e-4, 1), min_size=1, max_size=4),
                         st.lists(st.one_of(st.floats(-1, 0), st.just(math.nan)), max_size=2)),
    "task_speed_mps": mostly(st.floats(1e-3, 10), st.sampled_from([-1.0, 0.0, math.inf])),
    # negative seeds are left out: numpy refuses them with a ValueError today, and refusing them
    # in the spec is the spec-typing change (issue 11, helper "spec")
    "seed": st.integers(0, 2**31),
    "robot": mostly(st.just("planar"), st.sampled_from(["ur5-typo", ""])),
    "rank_rtol": mostly(st.floats(1e-14, 1e-2), st.just(0.0)),
    "characteristic_length_m": mostly(st.floats(1e-3, 10.0), st.just(-1.0)),
    "name": mostly(st.sampled_from(["lab-x", "ok.name", "A_1"]),
                   st.sampled_from(["../../escape", "/abs", ".hidden", "a b"])),
    "unknown_key": st.integers(0, 3),
    "posture_rad": st.dictionaries(st.sampled_from(["joint1", "nope"]), st.floats(-3, 3),
                                   max_size=2),
}


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else ("inf" if value == math.inf else
                                                 ("-inf" if value == -math.inf else repr(value)))
    if isinstance(value, int):
        return str(value)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f'"{k}" = {_toml_value(v)}' for k, v in value.items()) + "}"
    raise TypeError(value)


@st.composite
def lab_files(draw: st.DrawFn) -> dict[str, Any]:
    spec: dict[str, Any] = {"robot": "planar", "jacobian": "position"}
    spec.update(draw(tick_safe))
    keys = draw(st.lists(st.sampled_from(sorted(optional)), max_size=3, unique=True))
    for key in keys:
        spec[key] = draw(optional[key])
    return spec


@settings(max_examples=60, deadline=None)
@given(lab_files())
def test_a_lab_file_runs_or_fails_with_a_jacolab_error(spec: dict[str, Any]) -> None:
    from jacolab.api import run_lab

    text = "".join(f"{k} = {_toml_value(v)}\n" for k, v in spec.items())
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp, "prop-lab.toml")
        path.write_text(text, encoding="utf-8")
        try:
            record = run_lab(str(path), out=None, plots=False)
        except JacolabError as exc:
            event(f"refused: {type(exc).__name__}")
            assert str(exc), "a JacolabError must carry a message"
            return
    event("ran")
    assert record.traces.t_s, "a run that succeeds has ticks"
    assert len(record.traces.t_s) <= 101
