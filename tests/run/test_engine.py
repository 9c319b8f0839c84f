"""``engine = "pinocchio"``: the same lab, the same record numbers, the engine named."""

from __future__ import annotations

import numpy as np
import pytest

from jacolab.errors import SpecError
from jacolab.run.lab import run_lab


@pytest.mark.parametrize("lab", ["lab-ur5", "lab-panda"])
def test_both_engines_give_the_same_traces(lab: str) -> None:
    kw = {"out": None, "duration_s": 0.3}
    pb = run_lab(lab, **kw)
    pin = run_lab(lab, engine="pinocchio", **kw)
    assert pb.config.engine == "pybullet"
    assert pin.config.engine == "pinocchio"
    assert "computeFrameJacobian" in pin.latency.measured
    assert "calculateJacobian" in pb.latency.measured
    for kind, trace in pb.traces.kinds.items():
        other = pin.traces.kinds[kind]
        np.testing.assert_allclose(other.sigma, trace.sigma, rtol=0, atol=1e-12)
        np.testing.assert_allclose(other.w, trace.w, rtol=0, atol=1e-12)
        assert other.rank == trace.rank
    assert [(e.kind, e.threshold, e.tick) for e in pin.events] == \
        [(e.kind, e.threshold, e.tick) for e in pb.events]


def test_servo_labs_refuse_the_pinocchio_engine() -> None:
    with pytest.raises(SpecError, match="sweep labs only"):
        run_lab("lab-ur5-servo", out=None, engine="pinocchio")
