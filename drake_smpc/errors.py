"""The package's error types: what the user did, what the run did, and
(everything else) what we did.

- ``ConfigError``: bad input — a configuration file or field, a CLI value,
  an output path. Raised before anything is simulated where possible,
  naming the file, the field and what is allowed. The CLI prints it as one
  line and exits 2.
- ``DivergenceError``: a run that left the region where its numbers mean
  anything (a non-finite signal, the arm far outside its limits, the
  integrator giving up). ``simulate`` turns it into ``status: diverged``
  with the logs so far; the CLI exits 3.
- Anything else is a bug: the CLI lets its traceback through (exit 1).

Warnings (a reference that leaves the limits, meshes dropped, Drake's
parser warnings told against the model file) are ``DrakeSmpcWarning``s
issued with ``warnings.warn``, so a user can filter them
(``warnings.filterwarnings("ignore", category=DrakeSmpcWarning)``); the
CLI prints each as one line ``warning: ...``.
"""

import contextlib
import difflib
import sys
import warnings
from collections.abc import Iterable
from pathlib import Path

# The package's own files: a warning is told at the first frame outside.
_PACKAGE_DIRECTORY = str(Path(__file__).resolve().parent)


class ConfigError(ValueError):
    """Bad input (a ValueError, so ``except ValueError`` still sees it)."""


def did_you_mean(name: str, known: Iterable[str]) -> str:
    """`` did you mean 'X'?`` for the known name closest to ``name`` (a
    misspelling), else empty: for the messages that refuse an unknown
    name."""
    close = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
    return f" did you mean '{close[0]}'?" if close else ""


class IllPosedProblemError(ConfigError):
    """A configuration that loads but poses no solvable problem (q(0)
    outside the limits, margins wider than the limits). ``source`` names
    the file that holds the field: "scenario" or "parameters"; the CLI
    puts that file in front of the message."""

    def __init__(self, message: str, source: str) -> None:
        super().__init__(message)
        self.source = source


class DivergenceError(RuntimeError):
    """A run diverged (see the module doc)."""


class NonFiniteSignalError(DivergenceError, ValueError):
    """A system received or produced NaN or infinity."""


class DrakeSmpcWarning(UserWarning):
    """What the package warns about (see the module doc)."""


def warn(message: str) -> None:
    """Issues ``message`` as a ``DrakeSmpcWarning`` at the user's code
    (the first frame outside the package), so that Python's default filter
    shows it once per line of the user's that leads to it."""
    warnings.warn(
        message, DrakeSmpcWarning, skip_file_prefixes=(_PACKAGE_DIRECTORY,)
    )


@contextlib.contextmanager
def warnings_as_lines():
    """Within the block, the package's warnings print as one ``warning:
    ...`` line on stderr (the CLI's form, also in a sweep's worker
    processes); others as Python shows them."""
    with warnings.catch_warnings():
        show = warnings.showwarning

        def shown(message, category, filename, lineno, file=None, line=None):
            if issubclass(category, DrakeSmpcWarning):
                print(f"warning: {message}", file=sys.stderr)
            else:
                show(message, category, filename, lineno, file, line)

        warnings.showwarning = shown
        yield
