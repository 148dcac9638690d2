"""SIGTERM and SIGINT to `simulate` and `sweep` (local workers), sent for real (issue 19, 3).

Each signal is sent once the run is under way (its `.partial` folder made, its workers started)
and must end the tool with one line `phobos-elevator: interrupted by SIG...`, status 128 + the
signal, no `.partial` and no output folder left (the next run into the same --out is not
refused), and no worker process alive. A second Ctrl-C while the tool stops must not hang it.
"""

import contextlib
import os
from pathlib import Path
import select
import signal
import subprocess
import time

from graph_helpers import TOOL, wait_for
import pytest

# runs long enough that the signal lands mid-run, whatever the machine's speed: the lumped
# hovering ascent takes about 10 s of core (the rigid ascent's 0.1 s is over, figures and all,
# before a loaded test process sees its `.partial`: the signal then met a tool that had ended)
LONG_SIMULATE = ('simulate', 'hovering-ascent', '--set', 'tether_model=lumped')
LUMPED_SWEEP = ('sweep', 'hovering-ascent', '--set', 'tether_model=lumped',
                '--vary', 'm2_kg=50:150:8', '--workers', '2')
EXIT_S = 30.0          # generous: the machine is shared; a clean stop takes about 2 s


def start(out: Path, *args) -> subprocess.Popen:
    """Start the tool in its own session (a process group, as a shell job), writing `out`."""
    return subprocess.Popen([*TOOL, *args, '--out', str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            cwd=out.parent, env={**os.environ, 'MPLBACKEND': 'Agg'})


def children(pid: int) -> list[int]:
    """Return the processes `pid` has started and not yet reaped (Linux /proc)."""
    found = []
    for task in Path(f'/proc/{pid}/task').iterdir():
        found += [int(p) for p in (task / 'children').read_text().split()]
    return found


def running(pid: int) -> bool:
    try:
        with open(f'/proc/{pid}/stat') as stat:   # a zombie is not running
            return stat.read().rsplit(')', 1)[1].split()[0] != 'Z'
    except FileNotFoundError:
        return False


def partial(out: Path) -> Path:
    return out.with_name(out.name + '.partial')


def stopped(proc: subprocess.Popen, out: Path, signum: int) -> str:
    """Wait for the end; assert the one line, the status and nothing left; return the line."""
    stdout, stderr = proc.communicate(timeout=EXIT_S)
    assert 'Traceback' not in stderr, stderr[-3000:]
    assert stderr.splitlines() == [f'phobos-elevator: interrupted by '
                                   f'{signal.Signals(signum).name}'], stderr[-3000:]
    assert proc.returncode == 128 + signum
    assert stdout == ''
    assert not partial(out).exists() and not out.exists()
    return stderr.strip()


def wait_for_line(proc: subprocess.Popen, text: str, timeout: float) -> None:
    """Read stderr until a line holds `text` (the tool still running or not)."""
    deadline = time.monotonic() + timeout
    seen = ''
    while text not in seen:
        left = deadline - time.monotonic()
        assert left > 0, f'no line with {text!r} in {timeout:g} s; stderr so far: {seen!r}'
        if select.select([proc.stderr], [], [], left)[0]:
            line = proc.stderr.readline()
            assert line, f'stderr closed without {text!r}: {seen!r}'
            seen += line


def test_sigterm_to_simulate_leaves_no_partial_folder(tmp_path):
    signum = signal.SIGTERM
    out = tmp_path / 'run'
    proc = start(out, *LONG_SIMULATE)
    try:
        wait_for(lambda: partial(out).is_dir() or proc.poll() is not None, 120,
                 'the working folder')
        assert proc.poll() is None, proc.communicate()
        proc.send_signal(signum)
        stopped(proc, out, signum)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()


@contextlib.contextmanager
def _sweep_under_way(tmp_path):
    """Yield a lumped sweep with its two workers running (out, process, pids); clear it after."""
    out = tmp_path / 'sweep'
    proc = start(out, *LUMPED_SWEEP)
    workers = []
    try:
        wait_for(lambda: proc.poll() is not None or len(children(proc.pid)) >= 2, 120,
                 'the two worker processes')
        assert proc.poll() is None, proc.communicate()
        workers = children(proc.pid)
        yield out, proc, workers
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        for pid in workers:
            if running(pid):
                os.kill(pid, signal.SIGKILL)


def test_sigterm_to_sweep_stops_and_reaps_its_workers(tmp_path):
    with _sweep_under_way(tmp_path) as (out, proc, workers):
        proc.send_signal(signal.SIGTERM)           # to the sweep's process only, as `kill` does
        stopped(proc, out, signal.SIGTERM)
        assert [pid for pid in workers if running(pid)] == []


@pytest.mark.parametrize('second', ['at-once', 'after-the-line'])
def test_two_ctrl_c_to_sweep_do_not_hang_it(tmp_path, second):
    """Ctrl-C reaches the whole process group: the sweep and its workers."""
    with _sweep_under_way(tmp_path) as (out, proc, workers):
        os.killpg(proc.pid, signal.SIGINT)
        if second == 'after-the-line':
            wait_for_line(proc, 'interrupted', EXIT_S)
        os.killpg(proc.pid, signal.SIGINT)
        try:
            stdout, stderr = proc.communicate(timeout=EXIT_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f'the sweep still runs {EXIT_S:g} s after two Ctrl-C')
        assert 'Traceback' not in stderr, stderr[-3000:]
        if second == 'at-once':
            assert stderr.splitlines() == ['phobos-elevator: interrupted by SIGINT']
        assert proc.returncode == 128 + signal.SIGINT
        assert not partial(out).exists() and not out.exists()
        assert [pid for pid in workers if running(pid)] == []


# A signal raises its exception wherever the main thread is, inside a library's constructor
# too (CI caught one in llvmlite, compiling when SIGTERM came): the half-built object's
# destructor then fails when the exception is let go, and Python prints "Exception ignored in
# ... Traceback" after the tool's one line. `Half` is such an object, built when the signal lands.
HALF_BUILT = """
import signal, sys
from phobos_elevator_ros import cli

class Half:
    def __init__(self):
        signal.raise_signal(signal.SIGTERM)
        self.handle = 1

    def __del__(self):
        self.handle


def command(parser, argv):
    Half()

cli._run = command
sys.exit(cli.main(['simulate']))
"""


def test_a_signal_inside_a_library_constructor_still_ends_in_one_line():
    proc = subprocess.run([TOOL[0], '-c', HALF_BUILT], capture_output=True, text=True,
                          timeout=120)
    assert proc.stderr.splitlines() == ['phobos-elevator: interrupted by SIGTERM'], proc.stderr
    assert proc.returncode == 128 + signal.SIGTERM
