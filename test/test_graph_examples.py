"""The user examples in examples/.

An external controller driving a launched graph in lockstep, and a script that builds and spins the
graph itself.
"""

import os
from pathlib import Path
import subprocess
import sys

from graph_helpers import example_process, launch
from phobos_elevator_ros.bag.reader import read_messages
from phobos_elevator_ros.bag.summary import bag_summary

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / 'examples'
LAUNCH_TIMEOUT_S = 120.0


def _run(args, timeout, log):
    with open(log, 'w') as out:
        return subprocess.run([sys.executable, *args], cwd=ROOT, env=dict(os.environ),
                              stdout=out, stderr=subprocess.STDOUT, timeout=timeout)


def test_external_controller_drives_the_launched_graph(tmp_path):
    bag = tmp_path / 'bag'
    # ~1,000 control periods: long enough for the recorder (its own process) to have discovered
    # the controller, which started first, before the run ends
    target = 30000.0
    overrides = ['--set', f'reel_target_m={target}']
    with example_process(tmp_path / 'controller.log', 'external_controller.py',
                         '--scenario', 'classical-ascent', *overrides) as controller:
        done = launch(bag, 'classical-ascent', '--no-controller', '--processes', *overrides,
                      timeout=LAUNCH_TIMEOUT_S)
        controller_rc = controller.wait(timeout=20)   # it exits on /elevator/termination
    output = done.stdout + done.stderr
    assert done.returncode == 0, output
    assert 'completed' in output, output
    assert controller_rc == 0, (tmp_path / 'controller.log').read_text()

    summary = bag_summary(bag)
    assert summary['termination']['reason'] == 'completed'
    assert abs(summary['l1_m']['final'] - target) < 1e-6
    assert summary['slack_events'] == 0
    commands = [msg for _, _, _, _, msg in read_messages(bag, ['/elevator/reel_command'])]
    assert commands and {c.header.frame_id for c in commands} == {'external_controller'}
    assert [list(c.joint_names) for c in commands[:1]] == [['tether1_length']]


def test_script_builds_and_spins_the_graph(tmp_path):
    bag = tmp_path / 'bag'
    run = _run([str(EXAMPLES / 'run_graph_from_script.py'), '--bag', str(bag),
                '--set', 'reel_target_m=2000.0', '--max-wall', '60'], 90.0,
               tmp_path / 'script.log')
    output = (tmp_path / 'script.log').read_text()
    assert run.returncode == 0, output
    assert 'completed' in output and 'tether1_length' in output, output
    states = [msg for _, _, _, _, msg in read_messages(bag, ['/elevator/joint_states'])]
    assert len(states) > 10
    assert states[0].header.stamp.sec == 0
    assert abs(states[-1].position[2] - 2000.0) < 1e-6
    summary = bag_summary(bag)
    assert summary['termination']['reason'] == 'completed'
