"""Command line: ``drake-smpc simulate ...`` (also ``python -m drake_smpc``).

Errors in the configuration print one line and exit with status 2; the
package's warnings (``DrakeSmpcWarning``) print as one line each.
"""

from __future__ import annotations

import atexit
import os
import sys

from drake_smpc.cli.arguments import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    check_numbers,
    file_of,
)
from drake_smpc.cli.parser import make_parser
from drake_smpc.errors import (
    ConfigError,
    IllPosedProblemError,
    warnings_as_lines,
)


def main(argv: list[str] | None = None) -> int:
    """Runs one command. Exit status: 0 done, 2 bad input (``ConfigError``,
    one line), 3 a run diverged, 130 interrupted (Ctrl-C, one line); any
    other exception is a bug and keeps its traceback (exit 1)."""
    arguments = make_parser().parse_args(argv)
    arguments.argv = argv
    with warnings_as_lines():
        return _run(arguments)


def console_main() -> None:
    """The ``drake-smpc`` program (and ``python -m drake_smpc``): ``main``
    on the command line, then the process ends with its status at once,
    its ``atexit`` functions run and its output flushed. Everything a
    command writes is closed by then, and skipping the interpreter's
    teardown of Drake's, numba's and matplotlib's objects saves the user
    half a second per command. Under a profiler or tracer (``python -m
    cProfile``), and after a bug's exception (its traceback), the process
    ends the usual way."""
    status = main()
    if _observed():
        sys.exit(status)  # a profiler or tracer writes its output at exit
    atexit._run_exitfuncs()  # coverage's, a plugin's, logging's flush
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed pipe (| head): nothing to do
            pass
    os._exit(status)


def _observed() -> bool:
    """Whether a profiler, tracer, debugger or coverage tool watches this
    process (``sys.setprofile`` / ``settrace``, or a ``sys.monitoring``
    tool: Python 3.12's cProfile is one)."""
    if sys.getprofile() is not None or sys.gettrace() is not None:
        return True
    monitoring = getattr(sys, "monitoring", None)
    if monitoring is None:
        return False
    return any(monitoring.get_tool(tool) is not None for tool in range(6))


def _run(arguments) -> int:
    try:
        if arguments.plugin:
            from drake_smpc.closed_loop.registry import load_plugin

        for module in arguments.plugin:
            load_plugin(module)
        check_numbers(arguments)
        return arguments.run(arguments)
    except IllPosedProblemError as error:
        where = file_of(arguments, error.source)
        _say(f"drake-smpc: error: {where}: {error}")
        return EXIT_BAD_INPUT
    except ConfigError as error:
        _say(f"drake-smpc: error: {error}")
        return EXIT_BAD_INPUT
    except (KeyboardInterrupt, SystemError) as error:
        # Ctrl-C inside a compiled (numba) call reaches us as a SystemError
        # "returned a result with an exception set" caused by it.
        if not _interrupted(error):
            raise
        _say("drake-smpc: interrupted; finished results are kept")
        return EXIT_INTERRUPTED


def _say(line: str) -> None:
    """One line on stderr; on a terminal, over a progress bar that may be
    half drawn there (carriage return, clear to the line's end)."""
    stream = sys.stderr
    clear = "\r\033[K" if stream is not None and stream.isatty() else ""
    print(f"{clear}{line}", file=sys.stderr)


def _interrupted(error: BaseException | None) -> bool:
    while error is not None:
        if isinstance(error, KeyboardInterrupt):
            return True
        error = error.__cause__ or error.__context__
    return False
