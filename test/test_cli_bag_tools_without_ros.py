"""`summarize`, `plot` and `recover` work where rclpy and the ROS message packages are absent.

The CLI's main runs in a subprocess in which importing any of them raises ImportError (as the
core's test does), on the bag of a real run (conftest's `classical_run`), and its outputs equal
what the same code gives with ROS present. Every module of `bag/` imports there as well.
"""

import json
import struct
import subprocess
import sys

from matplotlib.image import imread
from phobos_elevator_ros import plotting
from phobos_elevator_ros.bag.reader import topic_counts
from phobos_elevator_ros.bag.summary import bag_summary
from phobos_elevator_ros.report import format_summary

BLOCKED = ('rclpy', 'rosidl_runtime_py', 'sensor_msgs', 'std_msgs', 'rosgraph_msgs',
           'diagnostic_msgs', 'nav_msgs', 'geometry_msgs', 'visualization_msgs',
           'trajectory_msgs')
PNG_SIGNATURE = b'\x89PNG\r\n\x1a\n'
FOOTER_BYTES = 8 + 29     # the closing magic and the footer record (opcode, length, 20 bytes)
DATA_END_BYTES = 13       # the data end record (opcode, length, CRC) before the summary

# runs the CLI's main once per command line in argv[2:] (JSON lists), records each one's exit
# status and stdout, and the ROS modules that were imported, as JSON in argv[1]
WITHOUT_ROS = """
import contextlib, importlib, io, json, pkgutil, sys
BLOCKED = {blocked!r}
for name in BLOCKED:
    sys.modules[name] = None              # any import of it now raises ImportError
import phobos_elevator_ros.bag
for module in pkgutil.iter_modules(phobos_elevator_ros.bag.__path__):
    importlib.import_module('phobos_elevator_ros.bag.' + module.name)
from phobos_elevator_ros.cli import main
report = {{'runs': []}}
for argv in map(json.loads, sys.argv[2:]):
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        status = main(argv)
    report['runs'].append([status, out.getvalue()])
report['ros_modules'] = sorted(m for m, v in sys.modules.items()
                               if m.split('.')[0] in BLOCKED and v is not None)
with open(sys.argv[1], 'w') as stream:
    json.dump(report, stream)
""".format(blocked=BLOCKED)


def cut_like_a_killed_recorder(bag, cut):
    """Write `cut`/cut_0.mcap: the run's MCAP file ending after its last chunk.

    Without data end, summary, footer and metadata.yaml, as a recorder killed after its last
    flush leaves it.
    """
    data = next(bag.glob('*.mcap')).read_bytes()
    footer = len(data) - FOOTER_BYTES
    assert data[footer] == 0x02, 'no footer record where the MCAP spec puts it'
    summary_start = struct.unpack_from('<Q', data, footer + 9)[0]
    data_end = (summary_start or footer) - DATA_END_BYTES
    assert data[data_end] == 0x0F, 'no data end record before the summary'
    cut.mkdir()
    (cut / 'cut_0.mcap').write_bytes(data[:data_end])


def test_summarize_plot_and_recover_run_without_rclpy(classical_run, tmp_path):
    done, bag, _ = classical_run
    assert done.returncode == 0, done.stderr[-3000:]
    figures, cut, recovered = tmp_path / 'figures', tmp_path / 'cut', tmp_path / 'recovered'
    cut_like_a_killed_recorder(bag, cut)
    commands = [['summarize', str(bag)], ['summarize', str(bag), '--json'],
                ['plot', str(bag), '--out', str(figures)],
                ['recover', str(cut), '--out', str(recovered)],
                ['summarize', str(recovered), '--json']]
    report_path = tmp_path / 'report.json'
    run = subprocess.run([sys.executable, '-c', WITHOUT_ROS, str(report_path),
                          *map(json.dumps, commands)],
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-3000:]
    report = json.loads(report_path.read_text())
    assert report['ros_modules'] == []
    (status_text, text), (status_json, as_json), (status_plot, plotted), \
        (status_recover, recover_out), (status_again, again) = report['runs']
    assert [status_text, status_json, status_plot, status_recover, status_again] == [0] * 5, \
        run.stderr[-3000:]

    # the summary equals the one this process (rclpy importable) computes from the bag
    summary = bag_summary(bag)
    assert as_json == json.dumps(summary, indent=2) + '\n'
    assert text == format_summary(summary) + '\n'
    assert summary['termination']['reason'] == 'completed'

    # the figures of a rigid run without release, as PNG files
    names = {'angles.png', 'tensions.png', 'lengths.png', 'scene.png'}
    assert plotted.split() == [str(figures / name) for name in
                               ('angles.png', 'tensions.png', 'lengths.png', 'scene.png')]
    assert {p.name for p in figures.iterdir()} == names
    width, height = (round(inches * plotting.DPI) for inches in plotting.SERIES_SIZE)
    for name in names:
        assert (figures / name).read_bytes()[:8] == PNG_SIGNATURE, name
        if name != 'scene.png':            # the scene: a square per view (scene_plot)
            assert imread(figures / name).shape[:2] == (height, width), name

    # the cut file is recovered whole: the same messages per topic, the same summary
    counts = topic_counts(bag)
    assert 'cut short' in recover_out and f'recovered {sum(counts.values())} messages' \
        in recover_out, recover_out
    assert topic_counts(recovered) == counts
    # but the wall time: `launch` recorded it in the summary.json beside the original only
    assert again == json.dumps({**summary, 'solver': {**summary['solver'], 'wall_s': None}},
                               indent=2) + '\n'
