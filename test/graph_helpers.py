"""Shared helpers of the graph tests: run the `phobos-elevator` tool in a subprocess."""

import os
import subprocess
import sys

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
SHORT_CLASSICAL = ['--set', 'reel_target_m=3000.0']


def launch(bag, *args, timeout=180):
    """`phobos-elevator launch ... --bag BAG` in its own process; returns CompletedProcess."""
    return subprocess.run([*TOOL, 'launch', *args, '--bag', str(bag)], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, 'MPLBACKEND': 'Agg'})


def raw_messages(bag, topic):
    """(log_time, data bytes) of one topic, straight from the MCAP file."""
    from mcap.reader import make_reader
    path = next(bag.glob('*.mcap'))
    with open(path, 'rb') as stream:
        reader = make_reader(stream)
        return [(m.log_time, m.data) for _, c, m in reader.iter_messages(topics=[topic])]
