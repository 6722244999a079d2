"""Command-line interface: ``motionopt COMMAND ...``.

Each command lives in :mod:`motionopt.commands` as a module with ``register(sub)``
(adds its parser, sets ``func``) and imports heavy libraries only when it runs, so that
``motionopt --help`` stays instant. Errors of the package become one line on stderr and
exit code 2; nothing prints a traceback for bad input. Every command runs inside a
:func:`motionopt.fileio.output_set` (its files are published together at the end, or
not at all) with SIGINT and SIGTERM routed to :mod:`motionopt.interrupts` (exit 130 or
143, one line, never a verdict).
"""

from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
from collections.abc import Sequence

from motionopt import __version__
from motionopt.errors import MotionOptError

_COMMAND_MODULES = (
    "profiles",
    "check",
    "reproduce",
    "bench",
    "evaluate",
    "sweep",
    "compare",
    "export",
    "simulate",
    "optimize",
    "pareto",
    "limits",
    "explore",
    "overlay",
    "modes",
)


class _Parser(argparse.ArgumentParser):
    """argparse that reports usage errors in one line with exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message}\n")


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every command registered."""
    parser = _Parser(prog="motionopt", description=__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=f"motionopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in _COMMAND_MODULES:
        importlib.import_module(f"motionopt.commands.{name}").register(sub)
    return parser


#: The longest error line printed [characters]: a message quoting a huge input (a CSV
#: header of a million columns) is cut, not printed whole.
MAX_MESSAGE_CHARS = 2000


def _check_outputs(args: argparse.Namespace) -> None:
    """Check (and create) every output path of the command before the work starts.

    A command declares its output options with ``set_defaults(outputs={attr: kind})``
    (kind ``"dir"`` or ``"file"``); by default ``--out`` is a folder. Missing folders
    are created now, inside the command's output set, so that an unusable path fails
    in one line before the work, and a run that writes nothing removes them again.
    """
    from motionopt.fileio import check_output_dir, check_output_file

    outputs = getattr(args, "outputs", None) or {"out": "dir"}
    create = getattr(args, "output_set", True)
    for attr, kind in outputs.items():
        value = getattr(args, attr, None)
        if value is None:
            continue
        option = "--" + attr.replace("_", "-")
        check = check_output_file if kind == "file" else check_output_dir
        check(value, option, create=create)


def _run(args: argparse.Namespace) -> int:
    from motionopt.fileio import output_set
    from motionopt.interrupts import hold_to_exit, raise_if_interrupted

    if not getattr(args, "output_set", True):
        # The command publishes its own files (a sweep appends a journal as it goes).
        _check_outputs(args)
        code = int(args.func(args) or 0)
        raise_if_interrupted()
        hold_to_exit()
        return code
    with output_set():
        _check_outputs(args)
        code = int(args.func(args) or 0)
        # An interrupt that C code swallowed (a CasADi call returning an error) is
        # still an interrupt: the run's files are discarded, no verdict is printed.
        raise_if_interrupted()
        # The run is complete: its files are published next, and a signal from here on
        # comes too late to stop it (it could land after the renames, and the run would
        # exit "interrupted" with its new files in place).
        hold_to_exit()
    return code


def _say(command: str, text: str) -> None:
    from motionopt.errors import clip
    from motionopt.interrupts import unwrapped_stderr

    prog = f"motionopt {command}" if command else "motionopt"
    print(f"{prog}: {clip(text, MAX_MESSAGE_CHARS)}", file=unwrapped_stderr(), flush=True)


def _interrupted(command: str, exc: BaseException) -> int:
    from motionopt.errors import Interrupted
    from motionopt.interrupts import pending

    signum = exc.signum if isinstance(exc, Interrupted) else (pending() or signal.SIGINT)
    info = Interrupted(signum)
    detail = getattr(exc, "detail", "")
    _say(command, f"interrupted ({info.signal_name}){': ' + detail if detail else ''}")
    return info.exit_code


def entry() -> None:
    """The ``motionopt`` program: :func:`main`, then exit with its code.

    Once main() has returned, the run is over (its files published or not): a signal
    arriving while the interpreter shuts down must not turn the outcome into a
    KeyboardInterrupt traceback or a kill, so SIGINT and SIGTERM are ignored from then
    on. A Ctrl-C before main() has installed its handlers (while it imports what they
    need, ~0.1 s) has not started the run: one line, exit 130, no traceback.
    """
    try:
        code = main()
    except KeyboardInterrupt as exc:
        code = _interrupted("", exc)
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)
    sys.exit(code)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the CLI; returns the process exit code.

    Bad input, an unusable output path and an OSError during the run: one line on
    stderr, exit 2. SIGINT or SIGTERM: the run stops, its unpublished files and
    temporary files are removed, one line says so, exit 130 or 143.
    """
    from motionopt import interrupts
    from motionopt.fileio import remove_temp_files

    restore = interrupts.install()
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        try:
            return _run(args)
        except KeyboardInterrupt as exc:  # Interrupted is one
            return _interrupted(args.command, exc)
        except BrokenPipeError:
            # The reader of stdout went away (``| head``): not an error of the run. Point
            # stdout at /dev/null so that the interpreter's final flush is quiet too.
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
            return 1
        except (MotionOptError, OSError) as exc:
            if interrupts.pending() is not None:
                return _interrupted(args.command, exc)
            # OSError: a write that failed during the run (disk full, permissions).
            _say(args.command, f"error: {exc}")
            return 2
        except Exception as exc:
            if interrupts.pending() is not None:  # a library's error from the interrupt
                return _interrupted(args.command, exc)
            raise
    except KeyboardInterrupt as exc:  # while the parser imports the commands
        return _interrupted("", exc)
    finally:
        with interrupts.deferred(raise_at_end=False):
            remove_temp_files()
            restore()
        # The run is over: a signal it held (hold_to_exit) must not stop what the caller
        # does next in this process (main() called from Python). After the block: reset
        # inside it was undone by the block's own end (the hold count left at -1).
        interrupts.reset()
