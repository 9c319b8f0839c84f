"""Warm a sweep worker: what a lab run imports or builds on its first call, done once.

The local pool's forkserver imports this module before it forks any worker
(:data:`jacolab.scale.engines.PRELOAD`), so every worker starts warm and receives only its
run's settings: importing it runs one tiny lab (:data:`WARM_LAB`, a few ticks, nothing saved),
which imports the runner's lazily imported modules (the cross-check, Pinocchio, the
provenance's package metadata, numpy's random and masked-array modules) and builds the record
models' validators, in the forkserver, once, instead of in each worker's first run. A failure
here only leaves the workers cold: each run raises its own errors as before.

Then everything alive in the forkserver is frozen (``gc.freeze``): the forked workers' cyclic
collections never walk the inherited heap (imports, schemas, the warm-up's caches), so those
pages are not copied into each worker by a collector pass, and a run's own
:func:`~jacolab.run.monitor.heap_frozen` finds the heap frozen already and leaves it so.
"""

from __future__ import annotations

import contextlib
import gc

WARM_LAB = "lab-ur5"
WARM_DURATION_S = 0.05
WARM_RATE_HZ = 100.0
"""A shipped lab and settings that run in milliseconds (6 ticks)."""


def warm_up() -> bool:
    """Run :data:`WARM_LAB` once, unsaved; True when it ran."""
    from jacolab.run.lab import run_lab

    with contextlib.suppress(Exception):
        run_lab(WARM_LAB, out=None, command="jacolab sweep (worker warm-up)",
                duration_s=WARM_DURATION_S, rate_hz=WARM_RATE_HZ)
        return True
    return False


warm_up()
gc.freeze()
