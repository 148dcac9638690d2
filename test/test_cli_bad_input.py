"""Bad input to `simulate` and `launch`, as a user gives it: real processes, real files.

Every case must exit with status 2 and print exactly one line on stderr,
`phobos-elevator: error: <parameter or file> = <value>: <reason or allowed range>`, with no
traceback, and must leave nothing behind: neither the --out / --bag folder nor its `.partial`
sibling, nor a default `runs/` folder in the working directory. `launch` must refuse before
it starts any node (about 1.5 s, the import of rclpy).

`simulate`'s cases run `cli.main` in this process (the scenario is read and refused before any
run: a process each would only add its start); a few of them, and every `launch` case, run the
tool as a real process as well, so that the process's own line and status are held too.
"""

import contextlib
import os
from pathlib import Path
import signal
import subprocess
import sys

from phobos_elevator_ros import cli
import pytest

TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']

# files written into the test's folder; {name} in an argument is replaced by its path
FILES = {
    'malformed.yaml': '/**:\n  ros__parameters:\n    m1_kg: [1, 2\n',
    'tabs.yaml': '/**:\n  ros__parameters:\n\tm1_kg: 10.0\n',
    'flat.yaml': 'scenario: flat\nconfiguration: classical\nm1_kg: 10.0\n',   # no /** block
    'empty.yaml': '',
    'list.yaml': '/**:\n  ros__parameters:\n    - m1_kg\n',
    'node-only.yaml': 'phobos_elevator_dynamics:\n  ros__parameters:\n    m1_kg: 10.0\n',
    'bad-value.yaml': '/**:\n  ros__parameters:\n    scenario: mine\n    m1_kg: heavy\n',
    'bad-geometry.yaml': ('/**:\n  ros__parameters:\n    configuration: hovering\n'
                          '    l1_m: 2000.0\n    reel_start_m: 10.0\n    reel_target_m: 5e4\n'),
}


def S(*items):
    """--set arguments."""
    return [arg for item in items for arg in ('--set', item)]


# (id, scenario-or-file, extra arguments, what the error line must contain)
CASES = [
    ('unknown-name', 'classical-ascent', S('colour=red'), ['colour', 'unknown parameter']),
    ('unknown-name-typo', 'hovering-ascent', S('m1=100.0'), ['m1 =', 'unknown parameter']),
    ('wrong-type-text', 'classical-ascent', S('m1_kg=heavy'), ['m1_kg', 'must be a number']),
    ('wrong-type-bool', 'classical-ascent', S('m2_kg=true'), ['m2_kg', 'must be a number']),
    ('wrong-type-empty', 'classical-ascent', S('m2_kg='), ['m2_kg', 'must be a number']),
    ('wrong-type-list', 'classical-ascent', S('reel_speed_mps=[0.5]'),
     ['reel_speed_mps', 'must be a number']),
    ('wrong-type-choice', 'classical-ascent', S('configuration=orbital'),
     ['configuration', 'must be one of classical, hovering']),
    ('nan', 'classical-ascent', S('theta1_rad=.nan'), ['theta1_rad', 'must be finite']),
    ('inf', 'classical-ascent', S('m2_kg=.inf'), ['m2_kg', 'must be finite']),
    ('minus-inf', 'hovering-ascent', S('theta2_rad=-.inf'), ['theta2_rad', 'must be finite']),
    ('overflowing-float', 'classical-ascent', S('total_length_m=1e400'),
     ['total_length_m', 'must be finite']),
    ('negative-mass', 'classical-ascent', S('m1_kg=-1'), ['m1_kg', 'allowed range (0, 1e+09]']),
    ('zero-mass', 'hovering-ascent', S('m2_kg=0'), ['m2_kg', 'allowed range (0, 1e+09]']),
    ('negative-length', 'classical-ascent', S('total_length_m=-100.0'),
     ['total_length_m', 'allowed range (0, 6e+06]']),
    ('zero-length', 'classical-ascent', S('reel_start_m=0'),
     ['reel_start_m', 'allowed range (0, 6e+06]']),
    ('zero-station-height', 'hovering-ascent', S('l1_m=0.0'), ['l1_m', 'allowed range']),
    ('ramp-too-long', 'classical-ascent', S('ramp_time_s=2e5'),
     ['ramp_time_s', 'do not fit the travel', 'allowed (0, 157048] s']),
    ('ramp-too-long-short-run', 'classical-ascent', S('reel_target_m=5000.0', 'ramp_time_s=1e4'),
     ['ramp_time_s', 'do not fit the travel of 4990 m']),
    ('zero-speed', 'classical-ascent', S('reel_speed_mps=0'),
     ['reel_speed_mps', 'allowed range (0, 1000]']),
    ('angle-out-of-range', 'classical-ascent', S('theta2_rad=2.0'),
     ['theta2_rad', 'allowed range [-1.5, 1.5]']),
    ('target-past-mars', 'hovering-ascent', S('reel_target_m=6e6'),
     ['reel_target_m', "past Mars's surface"]),
    ('target-past-range', 'hovering-ascent', S('reel_target_m=7e6'),
     ['reel_target_m', 'allowed range (0, 6e+06]']),
    ('station-below-l1', 'hovering-ascent', S('l1_m=2000'), ['l1_m', 'beyond L1']),
    ('classical-target-past-l', 'classical-ascent', S('reel_target_m=100000.0'),
     ['reel_target_m', 'must be below total_length_m']),
    ('start-equals-target', 'classical-ascent', S('reel_target_m=10.0'),
     ['reel_target_m', 'must differ from reel_start_m']),
    ('release-classical', 'classical-ascent', S('release_length_m=5e4'),
     ['release_length_m', 'only in the hovering configuration']),
    ('release-outside-travel', 'probe-release', S('release_length_m=2e6'),
     ['release_length_m', 'the reel travel']),
    ('rates-not-multiple', 'classical-ascent', S('control_rate_hz=0.01'),
     ['control_rate_hz', 'whole multiple']),
    ('set-without-equals', 'classical-ascent', S('m1_kg'), ['--set', 'name=value']),
    ('set-without-name', 'classical-ascent', S('=3'), ['--set', 'name=value']),
    ('unknown-scenario', 'no-such-scenario', [], ['no-such-scenario', 'unknown scenario',
                                                  'classical-ascent']),
    ('missing-file', '{missing.yaml}', [], ['missing.yaml', 'no such file']),
    ('directory', '{.}', [], ['scenario', 'no such file']),
    ('malformed-yaml', '{malformed.yaml}', [], ['malformed.yaml', 'malformed YAML line']),
    ('tabs-yaml', '{tabs.yaml}', [], ['tabs.yaml', 'malformed YAML line 3']),
    ('not-ros-params', '{flat.yaml}', [], ['flat.yaml', 'ROS 2 parameters YAML']),
    ('empty-file', '{empty.yaml}', [], ['empty.yaml', 'ROS 2 parameters YAML']),
    ('params-a-list', '{list.yaml}', [], ['list.yaml', 'ROS 2 parameters YAML']),
    ('node-block-only', '{node-only.yaml}', [], ['node-only.yaml', 'ROS 2 parameters YAML']),
    ('bad-value-in-file', '{bad-value.yaml}', [], ['m1_kg', 'must be a number']),
    ('bad-geometry-in-file', '{bad-geometry.yaml}', [], ['l1_m', 'beyond L1']),
    ('bad-override-of-file', '{bad-value.yaml}', S('m1_kg=-5'), ['m1_kg', 'allowed range']),
]

# found by these tests and fixed: regression cases
BUGS = [
    pytest.param('huge-integer', 'classical-ascent', S('m1_kg=1' + '0' * 400),
                 ['m1_kg'], id='huge-integer'),
    pytest.param('not-utf8', '{binary.yaml}', [], ['binary.yaml'], id='not-utf8'),
    pytest.param('gm-ratio', 'classical-ascent', S('gm_mars_m3ps2=1e30', 'gm_phobos_m3ps2=1.0'),
                 ['gm_'], id='extreme-gm-ratio'),
    pytest.param('value-echo', 'hovering-ascent', S('reel_target_m=6e6'),
                 ['reel_target_m = 6000000.0'], id='past-mars-echoes-the-value'),
]

# launch reads the scenario the same way: four cases (these three and the zero speed of
# test_simulate_and_launch_give_the_same_line) show that it refuses before starting the graph
LAUNCH_CASES = ['unknown-name', 'station-below-l1', 'malformed-yaml']


@pytest.fixture
def workdir(tmp_path):
    for name, text in FILES.items():
        (tmp_path / name).write_text(text)
    (tmp_path / 'binary.yaml').write_bytes(b'/**:\n  ros__parameters:\n    m1_kg: \xff\xfe\n')
    return tmp_path


def expand(arg: str, folder: Path) -> str:
    if arg.startswith('{') and arg.endswith('}'):
        return str(folder / arg[1:-1])
    return arg


@contextlib.contextmanager
def signal_handlers_kept():
    """`cli.main` answers SIGINT/SIGTERM itself and ignores them once done: restore pytest's."""
    kept = {sig: signal.getsignal(sig) for sig in cli.STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in kept.items():
            signal.signal(sig, handler)


def run_here(args: list, workdir: Path, capsys, monkeypatch) -> tuple:
    """Run `phobos-elevator ARGS` in this process from `workdir`: (status, stdout, stderr)."""
    monkeypatch.chdir(workdir)
    with signal_handlers_kept():
        try:
            status = cli.main(args)
        except SystemExit as stop:              # argparse's own refusals
            status = stop.code
    out, err = capsys.readouterr()
    return status, out, err


def run_process(args: list, workdir: Path) -> tuple:
    """Run `phobos-elevator ARGS` as a process of its own in `workdir`: (status, out, err)."""
    done = subprocess.run([*TOOL, *args], capture_output=True, text=True, timeout=120,
                          cwd=workdir, env={**os.environ, 'MPLBACKEND': 'Agg'})
    return done.returncode, done.stdout, done.stderr


def refuse(workdir: Path, command: str, target_option: str, scenario_arg: str, extra, expected,
           run=run_process):
    target = workdir / 'out' / 'never'
    args = [command, expand(scenario_arg, workdir), *extra, target_option, str(target)]
    status, stdout, stderr = run(args, workdir)
    assert 'Traceback' not in stderr, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    assert status == 2, (status, stderr)
    line = lines[0]
    assert line.startswith('phobos-elevator: error: ')
    for fragment in expected:
        assert fragment in line, f'{fragment!r} not in {line!r}'
    assert stdout == ''
    assert not target.exists() and not Path(str(target) + '.partial').exists()
    assert not (workdir / 'runs').exists()
    return line


@pytest.mark.parametrize('case, scenario_arg, extra, expected',
                         [pytest.param(*c, id=c[0]) for c in CASES] + BUGS)
def test_simulate_refuses(workdir, capsys, monkeypatch, case, scenario_arg, extra, expected):
    refuse(workdir, 'simulate', '--out', scenario_arg, extra, expected,
           run=lambda args, folder: run_here(args, folder, capsys, monkeypatch))


# one of each kind: an override, a scenario file, the command line's own form
PROCESS_CASES = ['unknown-name', 'malformed-yaml', 'set-without-equals']


@pytest.mark.parametrize('case, scenario_arg, extra, expected',
                         [pytest.param(*c, id=c[0]) for c in CASES if c[0] in PROCESS_CASES])
def test_simulate_refuses_in_a_process_of_its_own(workdir, case, scenario_arg, extra, expected):
    refuse(workdir, 'simulate', '--out', scenario_arg, extra, expected)


@pytest.mark.parametrize('case, scenario_arg, extra, expected',
                         [pytest.param(*c, id=c[0]) for c in CASES if c[0] in LAUNCH_CASES])
def test_launch_refuses_before_starting_the_graph(workdir, case, scenario_arg, extra, expected):
    refuse(workdir, 'launch', '--bag', scenario_arg, extra, expected)
    assert not (workdir / 'out').exists()          # not even the bag's parent folder


def test_simulate_and_launch_give_the_same_line(workdir):
    """Both read the scenario through the same code: the same words for the same mistake."""
    extra = S('reel_speed_mps=0')
    one = refuse(workdir, 'simulate', '--out', 'classical-ascent', extra, ['reel_speed_mps'])
    other = refuse(workdir, 'launch', '--bag', 'classical-ascent', extra, ['reel_speed_mps'])
    assert one == other


# every number option of every command has a range, checked while the command line is parsed:
# (arguments, the line); nothing starts, nothing is created (issue 19, 4)
OPTION_CASES = [
    (['launch', 'classical-ascent', '--wait-for-subscribers', '9223372036854775808'],
     "--wait-for-subscribers: '9223372036854775808' is not a whole number in [0, 120]"),
    (['launch', 'classical-ascent', '--wait-for-subscribers', '-1'],
     "--wait-for-subscribers: '-1' is not a whole number in [0, 120]"),
    (['replay', 'bag', '--wait-for-subscribers', '1.5'],
     "--wait-for-subscribers: '1.5' is not a whole number in [0, 120]"),
    (['replay', 'bag', '--rate', 'nan'], "--rate: 'nan' is not a number in (0, 1000]"),
    (['replay', 'bag', '--rate', '0'], "--rate: '0' is not a number in (0, 1000]"),
    (['replay', 'bag', '--clock-rate', '1e400'],
     "--clock-rate: '1e400' is not a number in (0, 1000]"),
    (['replay', 'bag', '--wait-timeout', '-1'],
     "--wait-timeout: '-1' is not a number in (0, 86400]"),
    (['sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:2', '--workers', 'two'],
     "--workers: 'two' is not a whole number in [1, 256]"),
    (['sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:2', '--worker-timeout', 'inf'],
     "--worker-timeout: 'inf' is not a number in (0, 86400]"),
    (['sweep', 'classical-ascent', '--vary', 'm1_kg=5:50:2', '--workers', '9' * 5000],
     "--workers: '" + '9' * 239 + '... is not a whole number in [1, 256]'),
]


def _with_output(args):
    return [*args, '--out' if args[0] == 'sweep' else '--bag', 'W'] if args[0] != 'replay' \
        else args


@pytest.mark.parametrize('args, expected', OPTION_CASES[:2], ids=['too-large', 'negative'])
def test_launch_refuses_a_wait_for_subscribers_out_of_range(tmp_path, args, expected):
    """The issue's two cases, as a user runs them: before, a SystemError traceback and W/ left."""
    done = subprocess.run([*TOOL, *_with_output(args)], capture_output=True, text=True,
                          timeout=120, cwd=tmp_path, env={**os.environ, 'MPLBACKEND': 'Agg'})
    assert done.stderr.splitlines() == [f'phobos-elevator: error: {expected}'], done.stderr
    assert done.returncode == 2 and done.stdout == ''
    assert list(tmp_path.iterdir()) == []                # no W/, no runs/


@pytest.mark.parametrize('args, expected', OPTION_CASES,
                         ids=[f'{a[0]}{a[-2]}={a[-1][:20]}' for a, _ in OPTION_CASES])
def test_a_number_option_out_of_its_range_is_refused_in_one_line(tmp_path, monkeypatch, capsys,
                                                                 args, expected):
    """The same check for every option, in this process (the parser refuses before any run)."""
    from phobos_elevator_ros.cli import build_parser
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as stop:
        build_parser().parse_args(_with_output(args))
    out, err = capsys.readouterr()
    assert err.splitlines() == [f'phobos-elevator: error: {expected}']
    assert stop.value.code == 2 and out == ''
    assert list(tmp_path.iterdir()) == []                # no W/, no runs/


def test_every_number_option_of_every_command_has_a_range():
    from phobos_elevator_ros.cli import build_parser
    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == 'command').choices
    unbounded = [f'{name} {action.option_strings[0]}'
                 for name, sub in commands.items() for action in sub._actions
                 if action.type in (int, float)]
    assert unbounded == []
    bounded = [f'{name} {action.option_strings[0]}'
               for name, sub in commands.items() for action in sub._actions
               if getattr(action.type, '__qualname__', '') == 'bounded.<locals>.check']
    assert len(bounded) == 9, bounded        # sweep's --runs and --seed among them


@pytest.mark.parametrize('args', [['scenarios'],
                                  ['simulate', 'classical-ascent', '--set', 'reel_target_m=500.0',
                                   '--out', 'run']], ids=['scenarios', 'simulate'])
def test_a_reader_closing_stdout_early_ends_the_tool_quietly(tmp_path, args):
    """As `phobos-elevator scenarios | head -1`, made certain: the reader has gone already."""
    read, write = os.pipe()
    os.close(read)
    try:
        done = subprocess.run([*TOOL, *args], stdout=write, stderr=subprocess.PIPE, text=True,
                              timeout=300, cwd=tmp_path, env={**os.environ, 'MPLBACKEND': 'Agg'})
    finally:
        os.close(write)
    assert done.stderr == ''
    assert done.returncode == 141               # 128 + SIGPIPE, as a shell reports `head`'s writer
    if args[0] == 'simulate':                   # the outputs were complete before the summary
        assert (tmp_path / 'run' / 'summary.json').is_file()
