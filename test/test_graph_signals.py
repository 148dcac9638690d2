"""`launch` stopped for real.

SIGINT/SIGTERM mid-run (one process and --processes), a --bag that cannot be created, a disk that
fills up during the run. Each ends with a closed, readable bag (or nothing at all), no process of
the graph left, a clear message and a documented status.
"""

import json
import os
import re
import signal
import subprocess

from graph_helpers import flushed_messages, Launch, TOOL, UserTool
from mcap.reader import make_reader
import pytest
from rosbags.highlevel import AnyReader
from rosbags.typesys import get_typestore, Stores
import yaml

# classical-ascent with a control period of 10 s (default 60 s): 199,980 s of sim time in
# 20,000 lockstep periods, ~16 s of wall time, so that a signal lands mid-run
FULL_RUN_T_S = 199_980.0
SLOWER = ('--set', 'telemetry_rate_hz=0.1', '--set', 'control_rate_hz=0.1')


def _start(bag, *args):
    return Launch(bag, 'classical-ascent', *SLOWER, *args)


def _states_recorded(bag) -> int:
    """How many joint states the recorder's periodic flushes have put in the bag's file."""
    path = bag / f'{bag.name}_0.mcap'
    return len(flushed_messages(path, ['/elevator/joint_states'])['/elevator/joint_states'])


def _alive(pid) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    with open(f'/proc/{pid}/stat') as stat:       # a zombie is not running
        return stat.read().rsplit(')', 1)[1].split()[0] != 'Z'


def _graph_processes(*needles):
    out = subprocess.run(['pgrep', '-af', '|'.join(re.escape(n) for n in needles)],
                         capture_output=True, text=True).stdout
    return [line for line in out.splitlines() if 'pgrep' not in line]


def _read_bag(bag):
    """{topic: count} of messages read with rosbags (whole bag, decoding each one)."""
    counts = {}
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        for connection, _, raw in reader.messages():
            reader.deserialize(raw, connection.msgtype)
            counts[connection.topic] = counts.get(connection.topic, 0) + 1
    return counts


@pytest.mark.parametrize('processes,signum', [
    (False, signal.SIGINT), (False, signal.SIGTERM),
    (True, signal.SIGINT), (True, signal.SIGTERM)],
    ids=['one-process-SIGINT', 'one-process-SIGTERM', 'processes-SIGINT', 'processes-SIGTERM'])
def test_a_signal_mid_run_stops_every_node_and_closes_the_bag(tmp_path, processes, signum):
    bag = tmp_path / 'bag'
    with _start(bag, *(['--processes'] if processes else [])) as graph:
        # under way: the file holds joint states (its schemas alone are some 20 kB)
        graph.wait_until(lambda: _states_recorded(bag) > 10, 40.0,
                         'the run to record joint states', poll_s=0.2)
        graph.process.send_signal(signum)
        done = graph.finish(40.0)
    out, err = done.stdout, done.stderr
    assert done.returncode == 128 + signum, err[-3000:]

    # no process of the graph left: the children the launcher reported, and anything naming
    # the bag or the graph's parameters file (by its whole path: other graphs may run here)
    pids = [int(p) for p in re.findall(r'started \w+ \(pid (\d+)\)', err)]
    assert len(pids) == (3 if processes else 0), err[-3000:]
    assert not [p for p in pids if _alive(p)]
    assert _graph_processes(str(bag), str(tmp_path / f'.{bag.name}.params.yaml')) == []
    assert not (tmp_path / f'.{bag.name}.params.yaml').exists()

    # the bag is finalised: metadata.yaml, MCAP summary and indexes
    assert (bag / 'metadata.yaml').is_file()
    with open(bag / 'bag_0.mcap', 'rb') as stream:
        mcap_summary = make_reader(stream).get_summary()
    assert mcap_summary is not None and mcap_summary.chunk_indexes
    assert 'Failed to publish log message to rosout' not in err, err[-3000:]

    # every message recorded is readable and counted in metadata.yaml
    read = _read_bag(bag)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    counted = {t['topic_metadata']['name']: t['message_count']
               for t in info['topics_with_message_count']}
    assert {k: v for k, v in counted.items() if v} == read
    assert info['message_count'] == sum(read.values())
    assert sum(mcap_summary.statistics.channel_message_counts.values()) == sum(read.values())
    assert read['/elevator/joint_states'] > 10

    # the summary says where it was interrupted: the last recorded joint state
    summary = json.loads((bag / 'summary.json').read_text())
    t_s = summary['termination']['t_s']
    assert summary['termination']['reason'] == 'interrupted'
    assert summary['termination']['signal'] == signal.Signals(signum).name
    assert 0.0 < t_s < FULL_RUN_T_S
    with AnyReader([bag], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        stamps = [reader.deserialize(raw, c.msgtype).header.stamp
                  for c, _, raw in reader.messages(
                      [c for c in reader.connections if c.topic == '/elevator/joint_states'])]
    assert t_s == pytest.approx(max(s.sec + s.nanosec * 1e-9 for s in stamps))
    assert f'interrupted at t = {t_s:.1f} s' in out, out
    # the dynamics node ended the run itself: its termination carries the evaluations made
    assert summary['solver']['rhs_evals'] > 10 * read['/elevator/joint_states']
    assert read['/elevator/termination'] == 1


def _catches(pid, signum) -> bool:
    """Whether process pid has a handler for signal signum (SigCgt of /proc/PID/status)."""
    with open(f'/proc/{pid}/status') as status:
        caught = next(line for line in status if line.startswith('SigCgt:')).split()[1]
    return bool(int(caught, 16) >> (signum - 1) & 1)


def _loading(graph, tool):
    """Wait until the CLI loads its commands.

    It catches SIGTERM (Python itself does not) until `main` restores the default (cli.py), a
    second or more later.
    """
    graph.wait_until(lambda: _catches(graph.pid, signal.SIGTERM), 60.0,
                     'the CLI to load its commands', poll_s=0.005)


def _waiting(graph, tool):
    """Wait until the graph is up and waits for the reader that never comes.

    The dynamics node offers /elevator/joint_states (this tool reads nothing).
    """
    graph.wait_until(lambda: tool.node.count_publishers('/elevator/joint_states') >= 1, 60.0,
                     'the dynamics node to wait for its readers', tool)


@pytest.mark.parametrize('stage', [_loading, _waiting], ids=['loading', 'waiting'])
def test_a_signal_during_start_up_is_one_line_and_leaves_nothing(tmp_path, stage):
    """SIGINT while the commands load.

    Or while the graph waits for a reader that never comes (--wait-for-subscribers 1): exit 130,
    one line, no bag folder left.
    """
    bag = tmp_path / 'bag'
    with UserTool() as tool, Launch(bag, 'classical-ascent', '--wait-for-subscribers',
                                    '1') as graph:
        stage(graph, tool)
        graph.process.send_signal(signal.SIGINT)
        done = graph.finish(60.0)
    err = done.stderr
    assert done.returncode == 130, err[-3000:]
    lines = [line for line in err.splitlines() if not line.startswith('[')]
    assert len(lines) == 1 and lines[0].startswith('phobos-elevator: '), err[-3000:]
    assert 'Traceback' not in err
    assert not bag.exists()


def _launch_quick(bag, timeout=60):
    return subprocess.run([*TOOL, 'launch', 'classical-ascent', '--set', 'reel_target_m=3000.0',
                           '--bag', str(bag)], capture_output=True, text=True, timeout=timeout)


def _assert_refused(done, bag):
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr[-3000:]
    assert len(lines) == 1 and lines[0].startswith(f'phobos-elevator: error: --bag = '
                                                   f"'{bag}': "), done.stderr
    assert 'recording to' not in done.stderr and not done.stdout
    return lines[0]


def test_a_bag_folder_that_is_not_empty_is_refused(tmp_path):
    bag = tmp_path / 'bag'
    bag.mkdir()
    (bag / 'keep.txt').write_text('mine')
    line = _assert_refused(_launch_quick(bag), bag)
    assert line.endswith('exists and is not empty')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['bag']
    assert [p.name for p in bag.iterdir()] == ['keep.txt']


def test_a_bag_under_a_regular_file_is_refused(tmp_path):
    # as root, a 0o500 folder is still writable; a path through a regular file is not
    blocker = tmp_path / 'somefile'
    blocker.write_text('not a folder')
    bag = blocker / 'sub' / 'bag'
    line = _assert_refused(_launch_quick(bag), bag)
    assert line.endswith(f'{blocker} is a file, not a folder')
    assert sorted(p.name for p in tmp_path.iterdir()) == ['somefile']


@pytest.fixture
def tiny_fs(tmp_path):
    """Yield a mount point for a small tmpfs (needs root: skipped where mount is refused)."""
    mounts = []

    def mount(name, options):
        point = tmp_path / name
        point.mkdir()
        done = subprocess.run(['mount', '-t', 'tmpfs', '-o', options, 'tmpfs', str(point)],
                              capture_output=True, text=True)
        if done.returncode:
            pytest.skip(f'cannot mount a tmpfs here: {done.stderr.strip()}')
        mounts.append(point)
        return point
    yield mount
    for point in reversed(mounts):
        subprocess.run(['umount', '-l', str(point)], check=False)


def test_a_bag_on_a_read_only_or_full_file_system_is_refused(tiny_fs):
    read_only = tiny_fs('ro', 'ro,size=1m')
    line = _assert_refused(_launch_quick(read_only / 'runs' / 'bag'), read_only / 'runs' / 'bag')
    assert line.endswith(f'{read_only} is on a read-only file system')

    full = tiny_fs('full', 'size=512k')
    with open(full / 'filler', 'wb') as filler:
        try:
            while True:
                filler.write(b'\0' * 65536)
                filler.flush()
        except OSError:
            pass
    bag = full / 'runs' / 'bag'
    line = _assert_refused(_launch_quick(bag), bag)
    assert re.search(r'only \d+ KiB free on the file system of .*needs at least', line), line
    assert sorted(p.name for p in full.iterdir()) == ['filler']


def test_a_disk_filling_up_mid_run_stops_the_run_and_keeps_the_bag(tiny_fs):
    disk = tiny_fs('disk', 'size=2m')      # the whole run's bag is ~3.4 MB
    bag = disk / 'bag'
    done = subprocess.run([*TOOL, 'launch', 'classical-ascent', '--bag', str(bag)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 1, done.stderr[-3000:]
    assert 'recording stopped' in done.stderr and 'left on its file system' in done.stderr
    assert 'phobos-elevator: error: run failed: recording_failed' in done.stderr
    summary = json.loads((bag / 'summary.json').read_text())
    assert summary['termination']['reason'] == 'recording_failed'
    assert 0.0 < summary['termination']['t_s'] < FULL_RUN_T_S
    assert 'recording_failed at t = ' in done.stdout
    with open(bag / 'bag_0.mcap', 'rb') as stream:
        assert make_reader(stream).get_summary() is not None
    read = _read_bag(bag)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['message_count'] == sum(read.values()) and read['/elevator/joint_states'] > 10
