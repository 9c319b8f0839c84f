"""The failure catalogue: one test per row of docs/failure-catalogue.md (cases in
tests/catalogue_cases.py). Each bad input or fault gives its exit code, a message holding the
stated phrase, no traceback and no signal death; the page is checked to be current."""

from __future__ import annotations

import importlib.util
import os
import sys
from collections.abc import Iterator
from concurrent.futures import Future, ThreadPoolExecutor
from pathlib import Path

import pytest
from typer.testing import CliRunner

from tests import warm
from tests.catalogue_cases import CASES, HANG_GUARD_S, ROOT, Case, base_record
from tests.text import prose

# A guard against a hang, never a timed assertion: generous, since every child case starts at
# once (8 threads) and a loaded 2-core CI machine slows each of them many times over.
GUARD_S = HANG_GUARD_S



CHILD_MODES = ("subprocess", "custom")


def _child(case: Case, tmp: Path) -> tuple[int, str]:
    """Run a case that works through child processes (thread-safe: own folder, own child)."""
    if case.mode == "custom":
        assert case.runner is not None
        return case.runner(tmp)
    assert case.setup is not None
    args = case.setup(tmp)
    env = {**os.environ, "PYTHONPATH": str(ROOT), "COLUMNS": "200"}
    env.pop("JACOLAB_LABS", None)
    # a warm child (tests/warm.py): its own process, cwd and file descriptors, as
    # `python -m jacolab` would be; what needs a cold interpreter is a "custom" case
    proc = warm.run(args, cwd=tmp, env=env, timeout=GUARD_S)
    return proc.returncode, (proc.stdout + proc.stderr).decode(errors="replace")


@pytest.fixture(scope="module")
def children(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
             ) -> Iterator[dict[str, tuple[Path, Future[tuple[int, str]]]]]:
    """Start every selected child-process case at once (they mostly wait on interpreter
    start-up), so the catalogue costs the slowest child, not the sum of all of them."""
    params = [getattr(item, "callspec", None) for item in request.session.items]
    selected = {c.params["case"].id for c in params
                if c is not None and isinstance(c.params.get("case"), Case)}
    base_record()
    jobs: dict[str, tuple[Path, Future[tuple[int, str]]]] = {}
    with ThreadPoolExecutor(max_workers=8) as pool:
        for case in CASES:
            if case.mode in CHILD_MODES and case.id in selected:
                tmp = tmp_path_factory.mktemp(case.id)
                jobs[case.id] = (tmp, pool.submit(_child, case, tmp))
        yield jobs


def _in_process(case: Case, tmp: Path) -> tuple[int, str]:
    if case.mode == "api":
        assert case.runner is not None
        return case.runner(tmp)
    assert case.setup is not None
    args = case.setup(tmp)
    from jacolab.cli import app

    result = CliRunner().invoke(app, args, catch_exceptions=True)
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        import traceback

        tb = "".join(traceback.format_exception(result.exception))
        pytest.fail(f"{case.id}: uncaught {type(result.exception).__name__}\n{tb}")
    return result.exit_code, result.output


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_catalogue(case: Case, tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                   children: dict[str, tuple[Path, Future[tuple[int, str]]]]) -> None:
    if case.mode in CHILD_MODES:
        tmp, future = children[case.id]
        code, text = future.result(timeout=4 * GUARD_S)
    else:
        tmp = tmp_path
        monkeypatch.chdir(tmp)
        monkeypatch.delenv("JACOLAB_LABS", raising=False)
        try:
            code, text = _in_process(case, tmp)
        finally:
            os.environ.pop("JACOLAB_LABS", None)
    shown = f"{case.id}: exit {code}, output:\n{text}"
    assert code >= 0, f"killed by signal {-code}: {shown}"
    assert "Traceback" not in text, shown
    assert code == case.exit, shown
    assert prose(case.message) in prose(text), shown
    if case.after is not None:
        case.after(tmp)


def test_catalogue_page_is_current(monkeypatch: pytest.MonkeyPatch,
                                   capsys: pytest.CaptureFixture[str]) -> None:
    """``python docs/make_catalogue.py --check``, its ``main`` called in this process (the
    script's process boundary is not what is checked: that the page is its rendering is)."""
    spec = importlib.util.spec_from_file_location("make_catalogue",
                                                  ROOT / "docs" / "make_catalogue.py")
    assert spec is not None and spec.loader is not None
    script = importlib.util.module_from_spec(spec)
    monkeypatch.setattr(sys, "path", list(sys.path))  # the script puts the checkout first
    spec.loader.exec_module(script)
    monkeypatch.setattr(sys, "argv", ["make_catalogue.py", "--check"])
    assert script.main() == 0, capsys.readouterr().out


def test_catalogue_is_big_enough_and_unique() -> None:
    ids = [c.id for c in CASES]
    assert len(ids) == len(set(ids))
    assert len(CASES) >= 80
