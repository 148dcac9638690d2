"""`summarize` and `plot` on a bag that was not closed (issue 10, item 10).

One line pointing to `recover`, exit status 2, nothing written. The bags are real: written by the
recorder's writer in a process killed with SIGKILL, or closed and then cut short.
"""

import os
from pathlib import Path
import struct
import subprocess
import sys

from phobos_elevator_ros.bag.writer import Rosbag2McapWriter
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
# a std_msgs/String in CDR: encapsulation header, length with the NUL, text, NUL
CDR = b'\x00\x01\x00\x00' + struct.pack('<I', 6) + b'hello\x00'
KILLED_WRITER = f"""
import os, signal, sys
from phobos_elevator_ros.bag.writer import Rosbag2McapWriter
writer = Rosbag2McapWriter(sys.argv[1], chunk_size=1024)
writer.add_topic('/chatter', 'std_msgs/msg/String')
for i in range(200):
    writer.write('/chatter', {CDR!r}, i, i)
writer.flush()
os.kill(os.getpid(), signal.SIGKILL)
"""


def run_tool(*args, cwd):
    return subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=120, cwd=cwd,
                          env={**os.environ, 'MPLBACKEND': 'Agg'})


def refused_line(cwd: Path, *args) -> str:
    before = sorted(p.name for p in cwd.iterdir())
    done = run_tool(*args, cwd=cwd)
    assert 'Traceback' not in done.stderr, done.stderr[-3000:]
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr[-3000:]
    assert done.returncode == 2, (done.returncode, done.stderr)
    assert done.stdout == ''
    assert sorted(p.name for p in cwd.iterdir()) == before      # no figures folder
    return lines[0]


def both_commands(cwd: Path, bag: str) -> str:
    """Summarize and plot give the same line for the same bag; return it."""
    line = refused_line(cwd, 'summarize', bag)
    assert refused_line(cwd, 'summarize', bag, '--json') == line
    assert refused_line(cwd, 'plot', bag, '--out', 'figures') == line
    return line


def test_a_bag_whose_writer_was_killed_points_to_recover(tmp_path):
    bag = tmp_path / 'killed'
    done = subprocess.run([sys.executable, '-c', KILLED_WRITER, str(bag)], capture_output=True,
                          timeout=120)
    assert done.returncode == -9, done.stderr
    assert (bag / 'killed_0.mcap').stat().st_size > 1024 and not (bag / 'metadata.yaml').exists()
    assert both_commands(tmp_path, 'killed') == (
        "phobos-elevator: error: BAG = 'killed': has no metadata.yaml, the bag was not closed "
        '(its recorder killed?): `phobos-elevator recover killed` rebuilds a closed bag from it')
    recovered = run_tool('recover', 'killed', cwd=tmp_path)          # the way out works
    assert recovered.returncode == 0, recovered.stderr
    assert '/chatter: ' in recovered.stdout


def test_a_bag_cut_short_after_its_metadata_points_to_recover(tmp_path):
    bag = tmp_path / 'cut'
    with Rosbag2McapWriter(bag, chunk_size=1024) as writer:
        writer.add_topic('/chatter', 'std_msgs/msg/String')
        for i in range(200):
            writer.write('/chatter', CDR, i, i)
    mcap = bag / 'cut_0.mcap'
    os.truncate(mcap, mcap.stat().st_size - 100)        # the footer and part of the summary
    assert both_commands(tmp_path, 'cut') == (
        "phobos-elevator: error: BAG = 'cut': cut_0.mcap has no MCAP footer, the bag was not "
        'closed (its recorder killed?): `phobos-elevator recover cut` rebuilds a closed bag '
        'from it')


@pytest.mark.parametrize('make, reason', [
    (lambda path: None, 'no such folder'),
    (lambda path: path.mkdir(), 'is not a bag (no metadata.yaml)'),
    (lambda path: path.write_text('x'), 'is not a folder'),
])
def test_a_folder_that_is_not_a_bag_is_one_line(tmp_path, make, reason):
    make(tmp_path / 'thing')
    assert both_commands(tmp_path, 'thing') == f"phobos-elevator: error: BAG = 'thing': {reason}"


def test_plot_into_a_file_is_one_line(tmp_path):
    (tmp_path / 'a-file').write_text('keep me')
    assert refused_line(tmp_path, 'plot', 'thing', '--out', 'a-file') == \
        "phobos-elevator: error: --out = 'a-file': exists and is not a folder"
    assert (tmp_path / 'a-file').read_text() == 'keep me'


def _chunk_messages(path: Path) -> list:
    """Return [(chunk start offset, its message count, its topics)] of an MCAP file (mcap)."""
    from mcap.records import Channel, Chunk, Message
    from mcap.stream_reader import breakup_chunk, StreamReader
    found, topics, offset = [], {}, 8
    with open(path, 'rb') as stream:
        for record in StreamReader(stream, emit_chunks=True, validate_crcs=True).records:
            if isinstance(record, Chunk):
                inner = list(breakup_chunk(record, validate_crc=True))
                topics.update((r.id, r.topic) for r in inner if isinstance(r, Channel))
                messages = [r for r in inner if isinstance(r, Message)]
                found.append((offset, len(messages), {topics[m.channel_id] for m in messages}))
            offset = stream.tell()      # unbuffered enough: StreamReader reads record by record
    return found


def test_a_real_run_s_bag_damaged_in_a_chunk(classical_run, tmp_path, capsys):
    """The launch's bag: its wall time and reason from summary.json; a changed chunk refused.

    `recover` keeps every other chunk (issue 19: it kept 8,972 of 17,008, all after the bad one
    dropped).
    """
    import json
    import shutil

    from phobos_elevator_ros.cli import main
    done, bag, _ = classical_run
    assert done.returncode == 0, done.stderr[-3000:]
    written = json.loads((bag / 'summary.json').read_text())
    assert main(['summarize', str(bag)]) == 0
    out = capsys.readouterr().out
    assert f"{written['termination']['reason']} at t = " in out.splitlines()[0], out
    assert out.rstrip().endswith(f"evaluations, {written['solver']['wall_s']:.2f} s wall"), out
    assert written['solver']['wall_s'] > 0.0

    copy = tmp_path / 'bag'
    shutil.copytree(bag, copy)
    path = next(copy.glob('*.mcap'))
    chunks = _chunk_messages(path)
    # how many chunks the recorder closed, and which holds the scenario (latched, recorded
    # whenever the recorder matched it), depend on the run's timing: damage the last chunk
    # without the scenario, so that the recovered bag is still a run's
    damaged = max((k for k, (_, _, topics) in enumerate(chunks)
                   if '/elevator/scenario' not in topics), default=len(chunks) - 1)
    start, lost, _ = chunks[damaged]
    assert chunks and lost > 0, chunks
    with open(path, 'r+b') as stream:           # a byte of its records, 200 bytes in
        stream.seek(start + 200)
        byte = stream.read(1)
        stream.seek(start + 200)
        stream.write(bytes([byte[0] ^ 0xFF]))
    assert main(['summarize', str(copy)]) == 2
    captured = capsys.readouterr()
    assert captured.out == '' and len(captured.err.splitlines()) == 1, captured
    assert f'{path.name}, chunk {damaged + 1} at byte {start}: CRC mismatch' \
        in captured.err, captured.err

    assert main(['recover', str(copy), '--out', str(tmp_path / 'saved')]) == 0
    out = capsys.readouterr().out
    total = sum(n for _, n, _ in chunks)
    assert f'recovered {total - lost} messages into {tmp_path / "saved"} ({lost} messages ' \
           'dropped)' in out, out
    if total > lost:           # a run recorded in one chunk leaves nothing to summarize
        assert main(['summarize', str(tmp_path / 'saved')]) == 0
        assert 'interrupted' not in capsys.readouterr().out
