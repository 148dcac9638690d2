"""A bag's contents are checked before they are used (issue 19, section 1).

A small run's bag is written by the package's own writer (no DDS), copied, and damaged on disk:
a value changed inside a chunk, 64 bytes overwritten in a chunk's records, a chunk's record
header, the summary section. Every reader (`summarize`, `plot`, `replay`) refuses it with one
line naming the file and the chunk, exit status 2, before anything is used; `recover` keeps
every intact chunk and says what it dropped. A bag without a termination message is not called
`interrupted`, and the wall time is the one `launch` recorded beside the bag, or none.
"""

import json
from pathlib import Path
import shutil
import struct

from mcap.reader import make_reader
import numpy as np
from phobos_elevator_ros import interfaces as ifc
import phobos_elevator_ros.bag
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import bag_summary
from phobos_elevator_ros.bag.types import typestore
from phobos_elevator_ros.bag.writer import Rosbag2McapWriter
from phobos_elevator_ros.cli import main
from phobos_elevator_ros.core import scenario
from phobos_elevator_ros.core.errors import ConfigurationError
import pytest
import yaml

N_STATES = 200
CHUNK_BYTES = 4096          # about 16 joint states a chunk: 14 chunks
MARK_N = 150.0 + 100.0      # T1 of state 150: a value found once in the file


def _stamp(ns):
    return typestore().types['builtin_interfaces/msg/Time'](sec=ns // 10**9, nanosec=ns % 10**9)


def _serialize(msg, type_name):
    return typestore().serialize_cdr(msg, type_name)


def write_run_bag(path: Path, termination: str | None = None) -> Path:
    """Write a bag as the graph records a classical ascent: scenario, states, a termination."""
    types = typestore().types
    sc = scenario.load('classical-ascent')
    with Rosbag2McapWriter(path, chunk_size=CHUNK_BYTES) as writer:
        writer.add_topic(ifc.SCENARIO, 'std_msgs/msg/String')
        writer.add_topic(ifc.JOINT_STATES, 'sensor_msgs/msg/JointState')
        writer.add_topic(ifc.TERMINATION, 'diagnostic_msgs/msg/DiagnosticStatus')
        text = yaml.safe_dump({'/**': {'ros__parameters': sc.as_parameters()}}, sort_keys=False)
        writer.write(ifc.SCENARIO, _serialize(types['std_msgs/msg/String'](data=text),
                                              'std_msgs/msg/String'), 0)
        for i in range(N_STATES):
            ns = i * 10**9
            msg = types['sensor_msgs/msg/JointState'](
                header=types['std_msgs/msg/Header'](stamp=_stamp(ns), frame_id=ifc.PHOBOS_FIXED),
                name=list(ifc.JOINTS), position=np.array([0.01, 0.02, 1000.0 + i, 2000.0]),
                velocity=np.array([0.0, 0.0, 1.0, 0.0]),
                effort=np.array([0.0, 0.0, 100.0 + i, 50.0]))
            writer.write(ifc.JOINT_STATES, _serialize(msg, 'sensor_msgs/msg/JointState'), ns)
        if termination is not None:
            status = types['diagnostic_msgs/msg/DiagnosticStatus'](
                level=0, name='elevator_dynamics', message=termination, hardware_id='',
                values=[types['diagnostic_msgs/msg/KeyValue'](key='t_s', value='199.0')])
            writer.write(ifc.TERMINATION, _serialize(
                status, 'diagnostic_msgs/msg/DiagnosticStatus'), N_STATES * 10**9)
    return path


@pytest.fixture
def bag(tmp_path):
    return write_run_bag(tmp_path / 'run')


def mcap_of(bag: Path) -> Path:
    return next(bag.glob('*.mcap'))


def chunks(bag: Path) -> list:
    """Return the chunk indexes of the bag's file (start offset, length), in file order."""
    with open(mcap_of(bag), 'rb') as stream:
        return sorted(make_reader(stream).get_summary().chunk_indexes,
                      key=lambda c: c.chunk_start_offset)


def chunk_at(bag: Path, offset: int) -> tuple[int, int]:
    """Return (number from 1, start offset) of the chunk holding byte `offset`."""
    for number, c in enumerate(chunks(bag), 1):
        if c.chunk_start_offset <= offset < c.chunk_start_offset + c.chunk_length:
            return number, c.chunk_start_offset
    raise AssertionError(f'byte {offset} is in no chunk')


def damaged(bag: Path, name: str, change) -> Path:
    """Return a copy of `bag` named `name` whose MCAP bytes went through `change(bytearray)`."""
    copy = bag.parent / name
    shutil.copytree(bag, copy)
    data = bytearray(mcap_of(copy).read_bytes())
    change(data)
    mcap_of(copy).write_bytes(bytes(data))
    return copy


def change_a_tension(data: bytearray) -> int:
    """Overwrite state 150's T1 with -999 N; return its byte offset."""
    at = data.find(struct.pack('<d', MARK_N))
    assert at > 0 and data.find(struct.pack('<d', MARK_N), at + 1) < 0
    data[at:at + 8] = struct.pack('<d', -999.0)
    return at


def run_cli(capsys, *argv) -> tuple[int, str, str]:
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def refused_everywhere(capsys, tmp_path, bag: Path) -> str:
    """Each reader refuses `bag` with the same one line, exit 2, nothing written; return it.

    `replay` of its lone .mcap file too, the file as BAG.
    """
    lines = {}
    for argv in (['summarize', bag], ['summarize', bag, '--json'],
                 ['plot', bag, '--out', tmp_path / 'figures'],
                 ['replay', bag, '--rate', '1000'],
                 ['replay', mcap_of(bag), '--rate', '1000']):
        status, out, err = run_cli(capsys, *argv)
        assert (status, out) == (2, ''), (argv, status, out, err)
        assert len(err.splitlines()) == 1, (argv, err)
        lines.setdefault(argv[1], set()).add(err.strip())
    assert not (tmp_path / 'figures').exists()
    (line,), (lone,) = lines[bag], lines[mcap_of(bag)]
    assert lone == line.replace(f"BAG = '{bag}'", f"BAG = '{mcap_of(bag)}'", 1)
    return line


def test_a_changed_value_is_refused_with_one_line_naming_the_file_and_chunk(
        bag, capsys, tmp_path):
    at = {}
    copy = damaged(bag, 'changed', lambda data: at.setdefault('offset', change_a_tension(data)))
    number, start = chunk_at(copy, at['offset'])
    line = refused_everywhere(capsys, tmp_path, copy)
    assert line == (
        f"phobos-elevator: error: BAG = '{copy}': run_0.mcap, chunk {number} at byte "
        f'{start}: CRC mismatch (its bytes changed after they were written); '
        f'`phobos-elevator recover {copy}` keeps its intact chunks')
    with pytest.raises(ConfigurationError, match='CRC mismatch'):
        list(read_messages(copy))


def overwrite_in_chunk(data: bytearray, start: int) -> None:
    """Overwrite 64 bytes 200 bytes into the chunk at `start` (its records, not its header)."""
    data[start + 200:start + 264] = bytes(range(0xC0, 0x100))


def test_a_damaged_chunk_structure_is_one_line_not_a_traceback(bag, capsys, tmp_path):
    start = chunks(bag)[len(chunks(bag)) // 2].chunk_start_offset
    copy = damaged(bag, 'smashed', lambda data: overwrite_in_chunk(data, start))
    number = len(chunks(bag)) // 2 + 1
    assert f'run_0.mcap, chunk {number} at byte {start}: CRC mismatch' in \
        refused_everywhere(capsys, tmp_path, copy)


def test_a_damaged_summary_is_one_line(bag, capsys, tmp_path):
    def change(data):
        footer = len(data) - 8 - 29          # the magic; the footer's opcode, length, 20 bytes
        summary_start = struct.unpack_from('<Q', data, footer + 9)[0]
        assert chunks(bag)[-1].chunk_start_offset < summary_start < footer
        data[summary_start + 20] ^= 0x01           # in its first record (a schema's name)
    copy = damaged(bag, 'summary', change)
    line = refused_everywhere(capsys, tmp_path, copy)
    assert ': run_0.mcap, byte ' in line and 'the summary section does not match its CRC' in line


def states_t(bag: Path) -> list[float]:
    return [m.header.stamp.sec for *_, m in read_messages(bag, [ifc.JOINT_STATES])]


@pytest.mark.parametrize('where', ['records', 'header'])
def test_recover_keeps_every_intact_chunk_and_says_what_it_dropped(bag, capsys, where):
    middle = chunks(bag)[len(chunks(bag)) // 2]
    start, number = middle.chunk_start_offset, len(chunks(bag)) // 2 + 1

    def change(data):
        if where == 'records':
            overwrite_in_chunk(data, start)
        else:               # the chunk's length: the reading resumes at the next intact chunk
            data[start + 1:start + 9] = struct.pack('<Q', 123)
    copy = damaged(bag, 'bad', change)
    # the messages of that chunk, from the intact original
    with open(mcap_of(bag), 'rb') as stream:
        lost = [m.log_time for _, _, m in make_reader(stream).iter_messages()
                if middle.message_start_time <= m.log_time <= middle.message_end_time]
    assert 10 <= len(lost) <= 20
    status, out, err = run_cli(capsys, 'recover', copy)
    assert status == 0, err
    kept = N_STATES + 1 - len(lost)
    assert f'{mcap_of(copy)}: ends with its footer; {len(chunks(bag)) - 1} intact ' \
           f'chunks, {kept} messages kept\n' in out, out
    assert f'  left out chunk {number} at byte {start}' in out, out
    if where == 'records':
        assert f' ({len(lost)} messages): CRC mismatch' in out, out
    assert f'recovered {kept} messages into {copy}-recovered ({len(lost)} messages dropped)' \
        in out, out
    assert 'interrupted' not in out
    every = states_t(bag)
    lost_s = {t // 10**9 for t in lost}
    assert states_t(Path(f'{copy}-recovered')) == [t for t in every if t not in lost_s]


def test_recover_of_a_file_cut_inside_a_chunk_does_not_call_its_loss_zero(bag, capsys):
    # the cut chunk's messages are lost with no index left to count them: no '0 dropped'
    middle = chunks(bag)[len(chunks(bag)) // 2]
    start = middle.chunk_start_offset

    def cut(data):
        del data[start + 200:]
    copy = damaged(bag, 'cut', cut)
    status, out, err = run_cli(capsys, 'recover', copy)
    assert status == 0, err
    assert f'{mcap_of(copy)}: cut short (ends inside a record at byte {start})' in out, out
    assert '(0 messages dropped)' not in out, out
    assert '0 counted messages dropped, and those of a chunk cut short or unindexed' in out, out
    kept = [t for t in states_t(bag) if t * 10**9 < middle.message_start_time]
    assert states_t(Path(f'{copy}-recovered')) == kept


def test_a_bag_without_termination_says_so_and_has_no_wall_time(bag, capsys):
    status, out, _ = run_cli(capsys, 'summarize', bag)
    assert status == 0
    assert 'interrupted' not in out and ' s wall' not in out, out
    assert ': no termination recorded, last state at t = 199.0 s' in out.splitlines()[0], out
    status, out, _ = run_cli(capsys, 'summarize', bag, '--json')
    summary = json.loads(out)
    assert summary['termination']['reason'] == 'not_recorded'
    assert summary['solver']['wall_s'] is None
    assert summary['messages'] == {ifc.SCENARIO: 1, ifc.JOINT_STATES: N_STATES,
                                   ifc.TERMINATION: 0}


def test_the_launcher_s_summary_gives_the_wall_time_and_its_reason_when_it_is_this_bag_s(
        tmp_path, capsys):
    bag = write_run_bag(tmp_path / 'full', termination='completed')
    written = bag_summary(bag)
    assert written['termination']['reason'] == 'completed'
    written['solver']['wall_s'] = 6.19                        # as `launch` writes it
    written['termination']['reason'] = 'recording_failed'     # the launcher's own verdict
    (bag / 'summary.json').write_text(json.dumps(written))
    status, out, _ = run_cli(capsys, 'summarize', bag)
    assert status == 0
    assert ': recording_failed at t = 199.0 s' in out.splitlines()[0], out
    assert out.rstrip().endswith('right-hand-side evaluations, 6.19 s wall'), out

    # a summary.json of another bag (other counts) is not this bag's
    written['messages'][ifc.JOINT_STATES] += 1
    (bag / 'summary.json').write_text(json.dumps(written))
    status, out, _ = run_cli(capsys, 'summarize', bag)
    assert ': completed at t = 199.0 s' in out.splitlines()[0] and ' s wall' not in out, out


def test_one_module_knows_which_mcap_files_make_up_a_bag():
    """Only bag/layout.py reads metadata.yaml's file list or globs for .mcap files."""
    package = Path(phobos_elevator_ros.bag.__file__).parent.parent
    readers = [p.relative_to(package).as_posix() for p in package.rglob('*.py')
               if p.name != 'layout.py' and any(
                   s in p.read_text() for s in ('relative_file_paths', "glob('*.mcap')"))]
    # the writer writes the list; launch asks whether anything was recorded at all
    assert sorted(readers) == ['bag/writer.py', 'commands/launch.py']


def test_a_message_that_does_not_decode_in_a_chunk_without_crc_is_one_line(bag, capsys):
    """A chunk whose writer computed no CRC (0, as the spec allows): the decoder's error."""
    def change(data):
        first = chunks(bag)[0].chunk_start_offset
        data[first + 9 + 24:first + 9 + 28] = bytes(4)        # its uncompressed_crc: none
        text = data.find(b'/**:')                            # the scenario's YAML text
        assert first < text < chunks(bag)[1].chunk_start_offset
        data[text - 4:text] = struct.pack('<I', 0xFFFFFFF0)  # its CDR string length
    copy = damaged(bag, 'nocrc', change)
    status, out, err = run_cli(capsys, 'summarize', copy)
    assert (status, out) == (2, ''), err
    assert len(err.splitlines()) == 1 and err.startswith(
        f"phobos-elevator: error: BAG = '{copy}': a std_msgs/msg/String message on "
        f'{ifc.SCENARIO} (log time 0 ns) does not decode ('), err


def test_launch_takes_the_last_state_s_stamp_only_from_a_chunk_that_passes_its_crc(bag):
    from phobos_elevator_ros.commands.launch import last_joint_state_s
    assert last_joint_state_s(bag) == float(N_STATES - 1)
    last = chunks(bag)[-1].chunk_start_offset
    assert last_joint_state_s(damaged(bag, 'last', lambda data: overwrite_in_chunk(data, last))) \
        is None


READERS = ('make_reader', 'StreamReader', 'SeekingReader', 'NonSeekingReader')


def test_every_mcap_reader_of_the_package_and_the_bench_checks_crcs():
    # issue 19: `bag/` checked its CRCs while launch and the bench read bags unchecked
    import ast
    root = Path(phobos_elevator_ros.bag.__file__).parents[2]
    unchecked = []
    for path in sorted([*(root / 'phobos_elevator_ros').rglob('*.py'),
                        *(root / 'bench').rglob('*.py'), *(root / 'examples').rglob('*.py')]):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call) and getattr(node.func, 'id', getattr(
                    node.func, 'attr', None)) in READERS:
                checks = [k for k in node.keywords if k.arg == 'validate_crcs']
                if not (checks and getattr(checks[0].value, 'value', None) is True):
                    unchecked.append(f'{path.relative_to(root)}:{node.lineno}')
    assert unchecked == []
