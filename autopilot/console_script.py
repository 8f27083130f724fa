"""What every console script shares (usv-autopilot, usv-plant, usv-sim, usv-swarm, usv-gcs):
``--version`` from the installed distribution's metadata, and a user's mistake (a missing file,
a busy port, output piped into ``head``, a missing optional extra) told in one line on stderr with
exit code 2 instead of a traceback. A bug still shows its traceback."""

from __future__ import annotations

import argparse
import errno
import os
import sys
from collections.abc import Callable

DISTRIBUTION = "usv-formation-autopilot"
EXIT_USER_MISTAKE = 2
# optional imports -> the pyproject.toml extras that install them
EXTRAS_OF_MODULE = {"matplotlib": ("sim", "gcs"), "mavsdk": ("interop",), "MAVProxy": ("interop",),
                    "foxglove": ("foxglove",), "dask": ("dist",), "distributed": ("dist",)}


class UserMistake(Exception):
    """A mistake the user can fix; the message is the whole report (one line)."""


class PortBusy(UserMistake):
    """A port this process must listen on is taken (often: another instance is running)."""


class Parser(argparse.ArgumentParser):
    """argparse with the one-line error of every other mistake: ``prog: error: <what> (prog
    --help)``, exit 2, no usage block (subcommands inherit it through add_subparsers)."""

    def error(self, message: str):
        top = self.prog.split()[0]
        self.exit(EXIT_USER_MISTAKE, f"{self.prog}: error: {message} (see {top} --help)\n")


def _number(kind, low: float, inclusive: bool, what: str):
    """An argparse ``type=`` for a finite number >= low (inclusive) or > low: a bad value is
    argparse's one-line error naming the option, exit 2."""
    import math

    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
        if not math.isfinite(value) or value < low or (value == low and not inclusive):
            raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
        return value
    parse.__name__ = what  # argparse names the type in its message
    return parse


positive_float = _number(float, 0.0, False, "a number > 0")
non_negative_float = _number(float, 0.0, True, "a number >= 0")
positive_int = _number(int, 1, True, "an integer >= 1")
non_negative_int = _number(int, 0, True, "an integer >= 0")


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version(DISTRIBUTION)
    except PackageNotFoundError:  # run from a source tree that was never installed
        from autopilot import __version__

        return __version__


def add_version_flag(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--version", action="version", version=f"{ap.prog} {version()}")


def _mistake_line(exc: BaseException) -> str | None:
    """The one line for a user's mistake, or None when exc is a bug (re-raised)."""
    if isinstance(exc, UserMistake):
        return str(exc)
    if isinstance(exc, BrokenPipeError):
        return "output closed early (broken pipe)"
    if isinstance(exc, (FileNotFoundError, IsADirectoryError, NotADirectoryError, PermissionError)):
        return f"{exc.strerror}: {exc.filename}" if exc.filename else str(exc)
    if isinstance(exc, OSError) and exc.errno == errno.EADDRINUSE:
        return f"port busy: {exc.strerror}"
    if isinstance(exc, ModuleNotFoundError) and (exc.name or "").split(".")[0] in EXTRAS_OF_MODULE:
        extras = EXTRAS_OF_MODULE[exc.name.split(".")[0]]
        return f"this needs {exc.name}, from the {'/'.join(extras)} extra: deploy/bootstrap.sh {' '.join(extras)}"
    return None


def run(prog: str, main: Callable[[list[str] | None], int], argv: list[str] | None = None) -> int:
    """main(argv), with a user's mistake reported as ``prog: error: <line>`` and exit code 2."""
    try:
        rc = main(argv)
        sys.stdout.flush()  # here, not at exit: a closed pipe is then a BrokenPipeError caught below
        return rc
    except Exception as exc:  # noqa: BLE001 - sorted below: mistakes get one line, bugs re-raise
        line = _mistake_line(exc)
        if line is None:
            raise
        broken_pipe = isinstance(exc, BrokenPipeError)
    try:
        if broken_pipe:  # stdout is the closed pipe: point it at /dev/null so the exit flush is silent
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        else:
            sys.stdout.flush()
    except (OSError, ValueError, AttributeError):
        pass
    print(f"{prog}: error: {line}", file=sys.stderr)
    return EXIT_USER_MISTAKE
