"""Command-line entry point: ``phobos-elevator <command> [options]``.

Each sub-command lives in its own module of `commands` exposing ``register(parser)``, which
adds its arguments and calls ``parser.set_defaults(func=handler)``; the handler receives the
parsed ``argparse.Namespace`` and returns an exit code. Add such modules to `COMMANDS`. Only the
module of the command named on the command line is imported: `replay` and `recover` run without
NumPy, Numba or the physics core (test_cli_startup).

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
import importlib
import os
import select
import signal
import sys

# Loading a command (NumPy, Numba, the core) takes a second or more: a Ctrl-C meanwhile is
# noted here and answered by `main` once it is loaded, rather than lost inside an import.
_EARLY_SIGNALS = []
for _sig in (signal.SIGINT, signal.SIGTERM):
    signal.signal(_sig, lambda number, frame: _EARLY_SIGNALS.append(number))

from . import __version__  # noqa: E402
from .core.errors import ElevatorError  # noqa: E402

# The sub-commands (each a module of `commands` of that name) and their one-line help.
COMMANDS = {
    'simulate': 'run a scenario through the physics core (no ROS)',
    'launch': 'run a scenario through the ROS 2 graph and record it',
    'summarize': 'summary of a recorded bag',
    'plot': 'figures of a recorded bag',
    'scenarios': 'list the built-in scenarios',
    'replay': 'republish a recorded bag with its timing (like ros2 bag play)',
    'recover': 'rebuild a complete bag from a cut-short (recorder killed) or damaged one',
    'sweep': 'run a scenario over a grid of parameter values, in parallel',
}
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


def build_parser(loaded=tuple(COMMANDS)) -> argparse.ArgumentParser:
    """Return the tool's parser with the arguments of the commands `loaded` (by default all).

    The other commands are there by name and help only (the top-level usage and choices).
    """
    parser = _Parser(
        prog='phobos-elevator',
        description='Phobos space elevator simulation and telemetry tools.')
    parser.add_argument('--version', action='version',
                        version=f'phobos-elevator {__version__}')
    subparsers = parser.add_subparsers(dest='command', metavar='COMMAND')
    subparsers.required = True
    for name, help_text in COMMANDS.items():
        command = subparsers.add_parser(name, help=help_text)
        if name in loaded:
            importlib.import_module(f'{__package__}.commands.{name}').register(command)
    return parser


def _named_command(args_list) -> tuple:
    """Return the command named by the first argument not an option, if it names one."""
    words = [word for word in args_list if not word.startswith('-')][:1]
    return tuple(word for word in words if word in COMMANDS)


def _stdout_closed() -> bool:
    """Tell whether stdout is a pipe whose reader has gone (poll reports POLLERR)."""
    try:
        poller = select.poll()
        poller.register(sys.stdout.fileno(), select.POLLOUT)
        return any(event & select.POLLERR for _, event in poller.poll(0))
    except (OSError, ValueError):
        return False


def main(argv=None) -> int:
    args_list = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_named_command(args_list))    # under the early signals' handler
    for sig in STOP_SIGNALS:
        signal.signal(sig, _interrupt)
    try:
        if _EARLY_SIGNALS:
            print('phobos-elevator: interrupted while starting; nothing was started',
                  file=sys.stderr)
            return 128 + _EARLY_SIGNALS[0]
        status = _run(parser, args_list)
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


def _run(parser, args_list) -> int:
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
