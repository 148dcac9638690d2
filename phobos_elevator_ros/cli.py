"""Command-line entry point: ``phobos-elevator <command> [options]``.

Each sub-command lives in its own module exposing ``register(subparsers)``,
which adds a parser and calls ``parser.set_defaults(func=handler)``; the
handler receives the parsed ``argparse.Namespace`` and returns an exit code.
Add such modules to ``_COMMANDS``.

Every command answers the same way to:

- a bad option (argparse's own checks and `commands.bounded`): one line
  ``phobos-elevator: error: ...`` naming the option and what is allowed, exit status 2;
- SIGINT or SIGTERM: `Interrupted` (a KeyboardInterrupt carrying the signal's number) is raised
  in the main thread, once; a further signal while the command stops, or once `main` has
  returned, is ignored (the stop is bounded: worker processes are terminated, not waited for).
  The command removes what it was writing (the run's own ``.partial``, `outputs.OutputFolder`),
  then one line
  ``phobos-elevator: interrupted by SIGTERM`` and exit status 128 + the number (130, 143), as a
  shell reports it. `launch` and `replay` have their own, documented answer (a closed bag and its
  summary; the counts replayed so far);
- a reader that closes stdout early (``| head``): the tool ends quietly with status 141
  (128 + SIGPIPE, as a program killed by SIGPIPE).
"""

import argparse
import os
import select
import signal
import sys

# Loading the commands (NumPy, Numba, the core) takes a second or more: a Ctrl-C meanwhile is
# noted here and answered by `main` once they are loaded, rather than lost inside an import.
_EARLY_SIGNALS = []
for _sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_sig, lambda number, frame: _EARLY_SIGNALS.append(number))

from . import __version__  # noqa: E402
from .commands import (  # noqa: E402
    launch,
    plot,
    recover,
    replay,
    scenarios,
    simulate,
    summarize,
    sweep,
)
from .core.errors import ElevatorError  # noqa: E402

# Sub-command modules, each exposing register(subparsers).
_COMMANDS = [simulate, launch, summarize, plot, scenarios, replay, recover, sweep]
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
_STOPPING = []          # the signal being answered


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM received (`signum`); raised in the main thread by `_interrupt`."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _interrupt(signum, frame) -> None:
    if not _STOPPING:            # a second signal must not break off the clean-up of the first
        _STOPPING.append(signum)
        # The exception lands wherever the main thread is, inside a library's constructor too
        # (llvmlite's, while Numba compiles): the half-built object's destructor fails once the
        # exception is let go. Such failures are the stop's own: not reported (docs: sys,
        # unraisablehook), so that the stop stays the one line below.
        sys.unraisablehook = _unreported
        raise Interrupted(signum)


def _unreported(unraisable) -> None:
    """Leave a destructor's failure after an interrupt unreported."""


class _Parser(argparse.ArgumentParser):
    """argparse with the tool's one-line errors, exit status 2 (usage: --help)."""

    def error(self, message):
        text = message[len('argument '):] if message.startswith('argument ') else message
        self.exit(2, f'phobos-elevator: error: {text}\n')


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog='phobos-elevator',
        description='Phobos space elevator simulation and telemetry tools.')
    parser.add_argument('--version', action='version',
                        version=f'phobos-elevator {__version__}')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    subparsers.required = True
    for module in _COMMANDS:
        module.register(subparsers)
    return parser


def _stdout_closed() -> bool:
    """Tell whether stdout is a pipe whose reader has gone (poll reports POLLERR)."""
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(event & select.POLLERR for _, event in poller.poll(0))
    except (OSError, ValueError):
        return False


def main(argv=None) -> int:
    for sig in STOP_SIGNALS:
        signal.signal(sig, _interrupt)
    try:
        if _EARLY_SIGNALS:
            print('phobos-elevator: interrupted while starting; nothing was started',
                  file=sys.stderr)
            return 128 + _EARLY_SIGNALS[0]
        status = _run(argv)
        sys.stdout.flush()
        return status
    except KeyboardInterrupt as stop:
        signum = getattr(stop, 'signum', signal.SIGINT)
        print(f'phobos-elevator: interrupted by {signal.Signals(signum).name}', file=sys.stderr)
        return 128 + signum
    except BrokenPipeError:
        if not _stdout_closed():
            raise
        # the Python recipe (docs: signal, "Note on SIGPIPE"): no further write to the pipe
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 128 + signal.SIGPIPE
    finally:
        # answered: the interpreter's own end (a second or two) must not die of a late signal
        # (Python restores SIG_DFL for its handlers when it finalises, not for SIG_IGN)
        for sig in STOP_SIGNALS:
            signal.signal(sig, signal.SIG_IGN)


def _run(argv) -> int:
    parser = build_parser()
    args_list = sys.argv[1:] if argv is None else list(argv)
    if not args_list:
        parser.print_help()
        return 2
    args = parser.parse_args(args_list)
    try:
        return int(args.func(args) or 0)
    except ElevatorError as exc:
        print(f'phobos-elevator: error: {exc}', file=sys.stderr)
        return 2 if isinstance(exc, ValueError) else 1
    except MemoryError:
        print('phobos-elevator: error: out of memory (MemoryError): the run stopped, nothing '
              'was kept', file=sys.stderr)
        return 1


if __name__ == '__main__':
    sys.exit(main())
