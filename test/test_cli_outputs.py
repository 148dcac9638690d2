"""The output folders of `simulate` and `sweep` (issue 10, items 2 and 10).

Real processes, real files. Concurrent runs keep their own results; nothing the tool did not create
in this run is removed; a bad --out or a full disk is one line, with nothing left behind.
"""

import json
import os
from pathlib import Path
import re
import subprocess
import sys

import numpy as np
from phobos_elevator_ros import __version__
from phobos_elevator_ros.core import scenario
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
SOURCE = Path(__file__).resolve().parent.parent
SHORT = ('--set', 'reel_target_m=500.0')          # a 1000 s run, about 0.3 s
FILES = {'summary.json', 'timeseries.csv', 'angles.png', 'tensions.png', 'lengths.png'}
DEFAULT_NAME = re.compile(r'runs/classical-ascent-\d{8}T\d{6}\.\d{6}Z-[0-9a-f]{6}$')


def env(**extra):
    return {**os.environ, 'MPLBACKEND': 'Agg', **extra}


def run_tool(*args, cwd=None, **extra):
    return subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=300, cwd=cwd,
                          env=env(**extra))


def start_tool(*args, cwd):
    return subprocess.Popen([*TOOL, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=cwd, env=env())


def one_line(done, status: int) -> str:
    """Return the single stderr line of a refused command (no traceback, nothing on stdout)."""
    assert 'Traceback' not in done.stderr, done.stderr
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert done.returncode == status, (done.returncode, done.stderr)
    assert lines[0].startswith('phobos-elevator: error: ')
    assert done.stdout == ''
    return lines[0]


def outputs_in(stdout: str) -> str:
    return stdout.strip().splitlines()[-1].removeprefix('outputs in ')


def assert_complete(folder: Path) -> dict:
    """Assert the folder holds a whole run: every file, the CSV as long as the summary says."""
    assert FILES <= {p.name for p in folder.iterdir()}
    summary = json.loads((folder / 'summary.json').read_text())
    table = np.genfromtxt(folder / 'timeseries.csv', delimiter=',', names=True)
    assert table['t_s'][-1] == pytest.approx(summary['t_end_s'])
    for name in ('angles.png', 'tensions.png', 'lengths.png'):
        assert (folder / name).read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    return summary


def test_concurrent_runs_with_the_default_folder_keep_distinct_complete_results(tmp_path):
    runs = [start_tool('simulate', 'classical-ascent', *SHORT, cwd=tmp_path) for _ in range(3)]
    results = [(run.wait(timeout=300), *run.communicate()) for run in runs]
    assert [status for status, _, _ in results] == [0, 0, 0], [err for _, _, err in results]
    folders = [outputs_in(out) for _, out, _ in results]
    assert len(set(folders)) == 3, folders
    for folder in folders:
        assert DEFAULT_NAME.match(folder), folder
        assert_complete(tmp_path / folder)
    assert sorted(p.name for p in (tmp_path / 'runs').iterdir()) == sorted(
        Path(f).name for f in folders)                 # no .partial left


def test_concurrent_runs_into_one_folder_one_wins_the_other_is_refused(tmp_path):
    out = tmp_path / 'shared'
    masses = (10.0, 20.0)
    runs = [start_tool('simulate', 'classical-ascent', *SHORT, '--set', f'm1_kg={m}',
                       '--out', str(out), cwd=tmp_path) for m in masses]
    results = [subprocess.CompletedProcess(run.args, run.wait(timeout=300), *run.communicate())
               for run in runs]
    statuses = [done.returncode for done in results]
    assert sorted(status != 0 for status in statuses) == [False, True], \
        [done.stderr for done in results]
    loser = results[statuses.index(0) ^ 1]
    line = one_line(loser, loser.returncode)
    assert line.startswith(f"phobos-elevator: error: --out = '{out}': ")
    assert assert_complete(out)['parameters']['m1_kg'] == masses[statuses.index(0)]
    if loser.returncode == 2:       # refused at the start: it found shared.partial or shared
        assert sorted(p.name for p in tmp_path.iterdir()) == ['shared']
    else:                           # started between the other's check and its rename
        assert loser.returncode == 1 and line.endswith(f"this run's outputs are in {out}.partial")
        assert assert_complete(tmp_path / 'shared.partial')['parameters']['m1_kg'] == \
            masses[statuses.index(0) ^ 1]


def test_an_unrelated_partial_folder_survives(tmp_path):
    precious = tmp_path / 'precious.partial'
    precious.mkdir()
    (precious / 'thesis.tex').write_text('years of work')
    done = run_tool('simulate', 'classical-ascent', *SHORT, '--out', str(tmp_path / 'precious'))
    line = one_line(done, 2)
    assert line.endswith(f'its working folder {precious} exists (another run writing there, or '
                         'one left behind: remove it if it is not needed)')
    assert (precious / 'thesis.tex').read_text() == 'years of work'
    assert sorted(p.name for p in tmp_path.iterdir()) == ['precious.partial']


def test_force_replaces_only_the_tool_s_own_files(tmp_path):
    out = tmp_path / 'mine'
    assert run_tool('simulate', 'classical-ascent', *SHORT, '--out', str(out)).returncode == 0
    (out / 'notes.txt').write_text('my notes')
    (out / 'probe.png').write_bytes(b'from an earlier probe run')   # a known output name
    refused = run_tool('simulate', 'classical-ascent', *SHORT, '--out', str(out))
    assert one_line(refused, 2).endswith('exists and is not empty (use --force to replace its '
                                         'outputs)')
    done = run_tool('simulate', 'classical-ascent', *SHORT, '--set', 'm1_kg=20.0',
                    '--out', str(out), '--force')
    assert done.returncode == 0, done.stderr
    assert (out / 'notes.txt').read_text() == 'my notes'
    assert not (out / 'probe.png').exists()            # stale: this run has no probe
    assert {p.name for p in out.iterdir()} == FILES | {'notes.txt'}
    assert assert_complete(out)['parameters']['m1_kg'] == 20.0
    assert sorted(p.name for p in tmp_path.iterdir()) == ['mine']


def test_summary_records_what_made_it(tmp_path):
    done = run_tool('simulate', 'classical-ascent', *SHORT, '--set', 'm2_kg=150',
                    '--out', str(tmp_path / 'run'))
    assert done.returncode == 0, done.stderr
    summary = assert_complete(tmp_path / 'run')
    expected = scenario.load('classical-ascent', {'reel_target_m': 500.0, 'm2_kg': 150})
    assert summary['parameters'] == expected.as_parameters()
    assert list(summary['parameters']) == [spec.name for spec in scenario.PARAMETERS]
    assert summary['overrides'] == {'reel_target_m': 500.0, 'm2_kg': 150}
    assert summary['package_version'] == __version__
    head = subprocess.run(['git', '-C', str(SOURCE), 'rev-parse', 'HEAD'], capture_output=True,
                          text=True)
    assert summary['git_revision'] == (head.stdout.strip() if head.returncode == 0 else None)

    # without git on the PATH the revision is unknown, and the run goes on
    no_git = tmp_path / 'no-git-here'
    no_git.mkdir()
    done = run_tool('simulate', 'classical-ascent', *SHORT, '--out', str(tmp_path / 'bare'),
                    PATH=str(no_git))
    assert done.returncode == 0, done.stderr
    assert assert_complete(tmp_path / 'bare')['git_revision'] is None


def test_sweep_records_what_made_it_and_keeps_other_files(tmp_path):
    out = tmp_path / 'sweep'
    out.mkdir()
    (out / 'notes.txt').write_text('my notes')
    args = ('sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:2', *SHORT, '--workers', '1',
            '--out', str(out))
    assert one_line(run_tool(*args), 2).endswith('exists and is not empty (use --force to '
                                                 'replace its outputs)')
    done = run_tool(*args, '--force')
    assert done.returncode == 0, done.stderr
    assert {p.name for p in out.iterdir()} == {'sweep.csv', 'sweep.json', 'sweep.png',
                                               'notes.txt'}
    made = json.loads((out / 'sweep.json').read_text())
    assert made['varied'] == {'m1_kg': [5.0, 50.0]}
    assert made['overrides'] == {'reel_target_m': 500.0}
    assert made['parameters']['reel_target_m'] == 500.0
    assert made['package_version'] == __version__ and 'git_revision' in made


@pytest.mark.parametrize('where, reason', [
    ('a-file', 'exists and is not a folder'),
    ('a-file/sub/run', '{tmp}/a-file is a file, not a folder'),
    ('.', 'is the current or the root folder: name a folder for the outputs (e.g. runs/mine)'),
])
def test_a_bad_out_is_one_line(tmp_path, where, reason):
    (tmp_path / 'a-file').write_text('keep me')
    for command in (('simulate', 'classical-ascent', *SHORT),
                    ('sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:2', *SHORT)):
        done = run_tool(*command, '--out', where, '--force', cwd=tmp_path)
        line = one_line(done, 2)
        assert line == (f"phobos-elevator: error: --out = '{where}': "
                        + reason.format(tmp=tmp_path)), line
        assert sorted(p.name for p in tmp_path.iterdir()) == ['a-file']
        assert (tmp_path / 'a-file').read_text() == 'keep me'


@pytest.fixture
def small_disk(tmp_path):
    """Yield a 2 MiB tmpfs (needs root: skipped where mount is refused), unmounted at the end."""
    point = tmp_path / 'disk'
    point.mkdir()
    done = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=2m', 'tmpfs', str(point)],
                          capture_output=True, text=True)
    if done.returncode:
        pytest.skip(f'cannot mount a tmpfs here: {done.stderr.strip()}')
    yield point
    subprocess.run(['umount', '-l', str(point)], check=False)


def test_a_full_disk_during_simulate_is_one_line_and_leaves_nothing(small_disk):
    # 20,000 samples: about 4 MB of timeseries.csv, twice the disk
    free = os.statvfs(small_disk).f_bavail
    out = small_disk / 'runs' / 'big'
    done = run_tool('simulate', 'classical-ascent', '--set', 'telemetry_rate_hz=0.1',
                    '--set', 'control_rate_hz=0.1', '--out', str(out))
    line = one_line(done, 1)
    assert line == (f"phobos-elevator: error: --out = '{out}': writing the outputs failed "
                    '(No space left on device); nothing was kept')
    assert list(small_disk.iterdir()) == []            # neither the .partial nor runs/
    assert os.statvfs(small_disk).f_bavail == free
