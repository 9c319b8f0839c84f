"""The Typer application, its consoles, and the one place user errors become exit codes.

Every :class:`~jacolab.errors.JacolabError` becomes a one-paragraph message on stderr and its
exit code (2 for bad input); an OS failure writing or reading output (disk full, name too long,
permission denied, read-only file system, broken pipe) is one paragraph and exit 2; Ctrl-C exits
130 and SIGTERM 143 (``128 + signal number``), with a message that says whether a record had
already been saved. Never a traceback.
"""

from __future__ import annotations

import contextlib
import errno
import functools
import re
import signal
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Annotated, Any, NoReturn, TypeVar

import typer
from rich.console import Console
from rich.markup import escape
from rich.text import Text
from typer.core import TyperGroup, _click
from typer.exceptions import Abort

from jacolab.errors import JacolabError

ClickException = _click.exceptions.ClickException

_DEFAULT_IN_HELP = re.compile(r"\s*\(default: ([^()]*)\)")


class JacolabGroup(TyperGroup):
    """The ``jacolab`` group: fixes every command's help once, as the commands are gathered.

    Help text is plain text, not rich markup, so units such as ``[deg]`` or ``[m/s]`` stay
    visible; every option shows its default: the value, ``(off)`` for an on/off flag, the
    ``(default: ...)`` its help states, or ``(not set)`` when leaving it out means "absent".
    Commands added by any module get the same treatment, with no per-option boilerplate.
    """

    def __init__(self, **attrs: Any) -> None:
        super().__init__(**attrs)
        for command in self.commands.values():
            if command.help:
                command.help = escape(command.help)
            for param in command.params:
                _plain_help_and_default(param)
            _plain_help_option(command)
        _plain_help_option(self)

    def get_params(self, ctx: Any) -> list[Any]:
        """The group's own options (``--version``, the completion flags added by Typer, ``-h``),
        flags without a ``<bool>`` type column."""
        params = super().get_params(ctx)
        for param in params:
            if getattr(param, "is_flag", False):
                param.metavar = ""
        return params

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True,
             windows_expand_args: bool = True, **kwargs: Any) -> Any:
        """Typer's main, with usage errors (unknown option, missing argument, bad value) as one
        ``Error:`` paragraph on stderr naming the bad value and where help is, exit 2, like every
        other error, instead of a usage line and a boxed panel."""
        if not standalone_mode:
            return super().main(args, prog_name, complete_var, False, windows_expand_args,
                                **kwargs)
        given = list(sys.argv[1:] if args is None else args)
        try:
            code = super().main(given, prog_name, complete_var, False, windows_expand_args,
                                **kwargs)
        except ClickException as exc:
            if type(exc).__name__ != "NoArgsIsHelpError":  # the help was printed already
                message = usage_message(exc, given)
                stderr_console().print(message, soft_wrap=True, markup=False)
                if "--json" in given:  # the command line asked for JSON: an error object too
                    ctx = getattr(exc, "ctx", None)
                    name = ctx.info_name if ctx is not None and ctx.parent is not None else (
                        next((a for a in given if not a.startswith("-")), "jacolab"))
                    _json_error(message, exc.exit_code, name)
            sys.exit(exc.exit_code)
        except Abort:
            stderr_console().print("Aborted.", markup=False)
            sys.exit(1)
        sys.exit(code or 0)


_PARSE_WORDS = (
    ("Value error, ", ""),
    ("Input should be a valid number, unable to parse string as a number", "must be a number"),
    ("Input should be a valid integer, unable to parse string as an integer",
     "must be a whole number"),
    ("Input should be a valid boolean, unable to interpret input", "must be true or false"),
)


def usage_message(exc: ClickException, args: list[str]) -> str:
    """One paragraph for a command-line parsing error: what is wrong (with the value given, for
    a bad option value) and which ``-h`` shows the options."""
    text = exc.format_message()
    for raw, words in _PARSE_WORDS:
        text = text.replace(raw, words)
    param = getattr(exc, "param", None)
    opts = list(getattr(param, "opts", []) or [])
    given = [args[i + 1] for i, a in enumerate(args[:-1]) if a in opts]
    if given and repr(given[-1]) not in text:
        text = text.replace(": must", f": {given[-1]!r} must", 1)
    text = text.rstrip(".")
    ctx = getattr(exc, "ctx", None)
    where = f" (see `{ctx.command_path} -h`)" if ctx else ""
    return f"Error: {text}{where}."


def _plain_help_option(command: Any) -> None:
    """``--help``/``-h`` of ``command`` without a ``<bool>`` type column (it takes no value)."""
    make = command.get_help_option

    def get_help_option(ctx: Any) -> Any:
        option = make(ctx)
        if option is not None:
            option.metavar = ""
        return option

    command.get_help_option = get_help_option


def _plain_help_and_default(param: Any) -> None:
    if param.help:
        param.help = escape(param.help)
    choices = _literal_choices(param)
    if choices:  # in the help text, where they wrap, not in the narrow type column
        param.metavar = "<choice>"
        param.help = f"{param.help or ''} Choices: {', '.join(choices)}.".strip()
    if getattr(param, "param_type_name", "") != "option" or param.required:
        return
    if getattr(param, "is_flag", False):
        param.metavar = ""  # an on/off flag takes no value: no "<bool>" type column
    if param.hidden or isinstance(param.show_default, str):
        return
    if param.is_bool_flag and not param.secondary_opts and not param.default:
        param.show_default = "off"
    elif param.default is None:
        stated = _DEFAULT_IN_HELP.search(param.help or "")
        if stated:
            param.help = (param.help[:stated.start()] + param.help[stated.end():]).strip()
            param.show_default = stated[1]
        else:
            param.show_default = "not set"


def _literal_choices(param: Any) -> tuple[str, ...]:
    """The values of an option typed ``Literal[...]`` (none for other types)."""
    import typing

    annotation = getattr(getattr(param, "type_descriptor", None), "annotation", None)
    args = typing.get_args(annotation)
    if typing.get_origin(annotation) is typing.Union:  # Literal[...] | None
        args = tuple(a for arg in args for a in typing.get_args(arg)
                     if typing.get_origin(arg) is typing.Literal)
    elif typing.get_origin(annotation) is not typing.Literal:
        return ()
    return tuple(str(a) for a in args)


def _version(value: bool) -> None:
    if value:
        from jacolab import __version__

        typer.echo(f"jacolab {__version__}")
        raise typer.Exit()


app = typer.Typer(
    name="jacolab",
    cls=JacolabGroup,
    help="Jacobian singularity labs on real arm models, saved as reproducible evidence records.",
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    context_settings={"help_option_names": ["-h", "--help"]},
)


@app.callback()
def _main_options(
    version: Annotated[
        bool, typer.Option("--version", "-V", callback=_version, is_eager=True,
                           help="Print the jacolab version and exit.")
    ] = False,
) -> None:
    """Jacobian singularity labs on real arm models, saved as reproducible evidence records."""

F = TypeVar("F", bound=Callable[..., Any])

JSON_HELP = ("Print exactly one JSON object on stdout and nothing else: command, version, "
             "exit_code and the results (docs/cli.md); progress is off and notes go to stderr. "
             "An error is one object too, with exit_code 2 and the message in error.")


def print_json(obj: Mapping[str, Any], exit_code: int = 0) -> NoReturn:
    """The one way a command answers ``--json``: write ``obj`` with the head keys (``command``,
    ``json_schema``, ``version``, ``exit_code``: :func:`jacolab.report.json_summary.envelope`)
    to stdout as one strict JSON object, then exit with ``exit_code``."""
    from jacolab import __version__
    from jacolab.report.json_summary import dumps, envelope

    sys.stdout.write(dumps(envelope(obj, __version__, exit_code)))
    sys.stdout.flush()
    raise typer.Exit(exit_code)


def _wants_json(kwargs: Mapping[str, Any]) -> bool:
    """True when a command was asked for JSON (``--json``, or ``compare --format json``)."""
    return kwargs.get("as_json") is True or kwargs.get("fmt") == "json"


def _json_error(message: str, exit_code: int, command: str | None = None) -> None:
    """Under ``--json``, the error's object on stdout (the paragraph is on stderr already)."""
    from jacolab import __version__
    from jacolab.report.json_summary import dumps, error_summary

    message = message.removeprefix("Error: ")
    if command is None:
        ctx = click_context()
        command = ctx.info_name if ctx is not None and ctx.info_name else "jacolab"
    with contextlib.suppress(OSError):  # stdout itself may be what failed
        sys.stdout.write(dumps(error_summary(command, message, __version__, exit_code)))
        sys.stdout.flush()


def click_context() -> Any:
    """The running command's click context, or None outside one."""
    from typer._click.globals import get_current_context

    return get_current_context(silent=True)


class WordWrapConsole(Console):
    """A rich Console that prints text wrapped at spaces, never inside a word.

    Plain rich soft wrap leaves a long line to the terminal, which breaks it mid-word at the
    edge, and rich's own wrapping leaves the space it broke at on the end of the line; here
    every printed string (unless ``soft_wrap=False`` is asked for) is wrapped to the console
    width at spaces with no trailing space, and a single word longer than the line (a long
    path) stays whole on its own line instead of being folded or cropped, so it can still be
    copied. Every console the commands print with is one of these; tables and other rich
    renderables are printed by rich as they are.
    """

    def print(self, *objects: Any, **kwargs: Any) -> None:
        if (kwargs.get("soft_wrap") is not False and objects
                and all(isinstance(o, str) for o in objects)):
            text = self.render_str(str(kwargs.pop("sep", " ")).join(objects),
                                   markup=kwargs.pop("markup", None),
                                   highlight=kwargs.pop("highlight", None),
                                   style=kwargs.pop("style", None) or "")
            objects = (Text("\n").join(self._word_wrap(text)),)
            kwargs["soft_wrap"] = True
        super().print(*objects, **kwargs)

    def _word_wrap(self, text: Text) -> list[Text]:
        from rich._wrap import divide_line

        lines: list[Text] = []
        for line in text.split("\n", allow_blank=True):
            for piece in line.divide(divide_line(line.plain, self.width, fold=False)):
                piece.rstrip()
                lines.append(piece)
        return lines


def stdout_console(width: int | None = None, *, wide: bool = False) -> Console:
    """The console results are printed with: the terminal's width (``COLUMNS``, else the
    terminal of stdin or stderr when stdout is piped, else 80); ``wide`` (``--wide``): tables
    show every column at full width, however wide (:func:`jacolab.report.fit.mark_wide`)."""
    console = WordWrapConsole(highlight=False, width=width)
    if wide:
        from jacolab.report.fit import mark_wide

        mark_wide(console)
    return console


def stderr_console() -> Console:
    return WordWrapConsole(stderr=True, highlight=False)


class Terminated(KeyboardInterrupt):
    """Raised by the SIGTERM handler the CLI installs, so SIGTERM unwinds like Ctrl-C
    (staging folders removed by ``finally`` blocks), then exits 143."""


_skip_teardown: list[bool] = []


def skip_teardown() -> None:
    """Have :func:`jacolab.cli.main` end this process with ``os._exit`` once the command has
    succeeded (:func:`exit_without_teardown`) instead of the interpreter's teardown.

    For commands whose process holds nothing that teardown still has to write: ``run`` (the
    record and its figures are written and closed, the plot workers reaped, before it
    returns). Measured on ``jacolab run lab-ur5 --no-plots`` (6 interleaved processes each,
    CPU time of the process): 0.955 -> 0.870 s; the teardown frees the record, its 3001-tick
    traces and every imported module one object at a time, a tenth of the run's CPU time.
    """
    _skip_teardown.append(True)


def teardown_skipped() -> bool:
    """True once :func:`skip_teardown` was called in this process (``main`` reads it)."""
    return bool(_skip_teardown)


def exit_without_teardown(code: int) -> NoReturn:
    """End the process now, as the interpreter would but without freeing its objects: wait for
    non-daemon threads, run the ``atexit`` handlers, flush stdout and stderr, ``os._exit``."""
    import atexit
    import os
    import threading

    for thread in threading.enumerate():
        if thread is not threading.current_thread() and not thread.daemon:
            thread.join()
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        with contextlib.suppress(OSError, ValueError, AttributeError):
            stream.flush()
    os._exit(code)


_signals_received: list[int] = []


def _on_signal(signum: int, frame: object) -> None:
    _signals_received.append(signum)
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def install_signal_handlers() -> None:
    """SIGINT and SIGTERM raise KeyboardInterrupt (SIGTERM: :class:`Terminated`) and are
    remembered, so an exception the interrupt caused on its way (a C extension's import turning
    it into ``ImportError``) is still reported as the interrupt, not as a traceback."""
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)


def interrupted_by_signal() -> bool:
    """True once SIGINT or SIGTERM has arrived in this process (with the handlers installed)."""
    return bool(_signals_received)


def interrupt_exit(exc: BaseException | None = None) -> int:
    """Print the truth about what an interrupted command left, and return its exit code."""
    from jacolab.record.io import saved_this_process

    term = isinstance(exc, Terminated) or (
        not isinstance(exc, KeyboardInterrupt) and signal.SIGTERM in _signals_received)
    saved = saved_this_process()
    what = "Terminated (SIGTERM)" if term else "Interrupted"
    if saved:
        where = ", ".join(str(p) for p in saved)
        message = (f"{what} after the record was saved: {where} is complete and valid; "
                   "nothing else was written.")
    else:
        message = f"{what}: nothing was written (no record, no staging folder left)."
    stderr_console().print(message, soft_wrap=True, markup=False, highlight=False)
    return 128 + (signal.SIGTERM if term else signal.SIGINT)


OS_OUTPUT_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.ENAMETOOLONG, errno.EACCES,
                              errno.EPERM, errno.EROFS, errno.EPIPE, errno.EISDIR})
"""OS errors that are the environment's, not a bug: reported as one paragraph, exit 2."""


_HINTS = {
    errno.ENOSPC: "the disk (or the file stdout goes to) is full: free space or write elsewhere",
    errno.EDQUOT: "the disk quota is exceeded: free space or write elsewhere",
    errno.ENAMETOOLONG: "a name is longer than the file system allows (255 bytes per name): "
                        "use a shorter path",
    errno.EACCES: "permission denied: choose a place you can write or read",
    errno.EPERM: "the operation is not permitted there: choose another place",
    errno.EROFS: "the file system is read-only: choose a writable place",
    errno.EPIPE: "the reader of the output went away (a closed pipe)",
    errno.EISDIR: "a folder was given where a file is needed",
}


def os_error_message(exc: OSError) -> str:
    """One paragraph for an OS failure (disk full, name too long, ...), with what to do."""
    where = f" ({exc.filename})" if exc.filename else " (writing to stdout)"
    hint = _HINTS.get(exc.errno or 0, "choose another place")
    return f"Error: {exc.strerror or exc}{where} [errno {exc.errno}]: {hint}."


def user_errors(func: F) -> F:
    """Turn a JacolabError or an environment OS error into a message and exit code, Ctrl-C into
    exit 130 and SIGTERM into 143."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return func(*args, **kwargs)
        except JacolabError as exc:
            # escaped: a message may hold brackets (`jacolab[animate]`, `[deg]`), not markup
            stderr_console().print(f"[bold red]Error:[/bold red] {escape(str(exc))}",
                                   soft_wrap=True)
            if _wants_json(kwargs):
                _json_error(f"Error: {exc}", exc.exit_code)
            raise typer.Exit(exc.exit_code) from None
        except KeyboardInterrupt as exc:
            raise typer.Exit(interrupt_exit(exc)) from None
        except typer.Exit:  # a command's own exit (e.g. its own interrupt message) stands
            raise
        except OSError as exc:
            if interrupted_by_signal():
                raise typer.Exit(interrupt_exit(exc)) from None
            if exc.errno not in OS_OUTPUT_ERRNOS:
                raise
            stderr_console().print(os_error_message(exc), soft_wrap=True, markup=False)
            if _wants_json(kwargs) and exc.filename:  # not stdout's own failure
                _json_error(os_error_message(exc), 2)
            raise typer.Exit(2) from None
        except Exception as exc:
            if interrupted_by_signal():  # e.g. ImportError from an interrupted C extension
                raise typer.Exit(interrupt_exit(exc)) from None
            raise

    return wrapper  # type: ignore[return-value]


class ProgressBar:
    """The ``progress(done, total)`` callback :func:`tick_progress` yields; :meth:`stage` gives
    the callback of a second line under the same bar (``run --animate``: ticks, then frames)."""

    def __init__(self, bar: Any, label: str, doing: str, unit: str) -> None:
        self._bar, self._label = bar, label
        self._stages = [(doing, unit)]
        self._tasks: dict[int, Any] = {}

    @property
    def started(self) -> bool:
        """True once a first tick (or frame) has been reported: the bar is on screen."""
        return bool(self._tasks)

    def _update(self, stage: int, done: int, total: int) -> None:
        if not self._tasks:
            self._bar.start()
        if stage not in self._tasks:
            doing, unit = self._stages[stage]
            self._tasks[stage] = self._bar.add_task(f"{self._label}: {doing}", total=total,
                                                    unit=unit)
        self._bar.update(self._tasks[stage], completed=done, total=total)

    def __call__(self, done: int, total: int) -> None:
        self._update(0, done, total)

    def stage(self, doing: str, unit: str) -> Callable[[int, int], None]:
        """A callback for a further stage, shown as its own line (``label: doing``)."""
        self._stages.append((doing, unit))
        index = len(self._stages) - 1
        return lambda done, total: self._update(index, done, total)


class _HiddenBar:
    """What :func:`tick_progress` drives when the bar is hidden (``--quiet``, stderr not a
    terminal): rich's ``Progress(disable=True)`` does nothing visible either, but importing
    rich's progress module costs about 5 ms of a run's start."""

    def start(self) -> None:
        """Nothing to show."""

    def stop(self) -> None:
        """Nothing shown."""

    def add_task(self, description: str, **fields: Any) -> int:
        """A task id (never shown)."""
        return 0

    def update(self, task: int, **fields: Any) -> None:
        """Nothing to show."""


@contextlib.contextmanager
def tick_progress(label: str, *, quiet: bool, doing: str = "ticking",
                  unit: str = "ticks") -> Iterator[ProgressBar]:
    """A ``label: ticking`` progress bar on stderr; yields the ``progress(done, total)`` callback.

    The bar appears at the first tick, so an input error found before the loop prints on a clean
    line; it is removed when the block ends, however it ends. ``quiet`` hides it, and so does a
    stderr that is not a terminal (a log file gets no bar and no blank line). ``doing`` and
    ``unit`` name the work (``drawing`` ``frames`` for an animation). A hidden bar is a
    :class:`_HiddenBar` (rich's progress module is not imported for it).
    """
    console = stderr_console()
    bar: Any
    if quiet or not console.is_terminal:
        bar = _HiddenBar()
    else:
        from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

        bar = Progress(TextColumn("{task.description}"), BarColumn(),
                       TextColumn("{task.completed}/{task.total} {task.fields[unit]}"),
                       TimeElapsedColumn(), console=console, transient=True)
    progress = ProgressBar(bar, label, doing, unit)
    try:
        yield progress
    finally:
        if progress.started:  # stopping a bar never started prints a stray blank line
            bar.stop()
