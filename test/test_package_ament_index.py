"""The environment `make install` made is an ament prefix, as a colcon install is.

With AMENT_PREFIX_PATH set to it, ament_index_python (what `ros2 pkg` and `ros2 run` read) finds
the package, its share folder and every executable in lib/phobos_elevator_ros/, and each of them
runs; bin/ holds only phobos-elevator of ours, nothing to shadow a user's PATH.
"""

import importlib.metadata
import importlib.util
import os
from pathlib import Path
import subprocess
import sys
import sysconfig

from package_helpers import config_files, node_executables, PKG, ROOT
import pytest

PREFIX = Path(sys.prefix)
NODES = ['elevator_dynamics', 'climber_controller', 'separation', 'probe_propagator', 'recorder']


@pytest.fixture
def ament_prefix(monkeypatch):
    """AMENT_PREFIX_PATH as the README sets it for the venv (here and in subprocesses)."""
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(PREFIX))
    return PREFIX


def _executable(name: str) -> Path:
    """Return what `ros2 run phobos_elevator_ros NAME` runs (ros2run's get_executable_path).

    An executable file NAME in <package prefix>/lib/<package>/.
    """
    from ament_index_python.packages import get_package_prefix
    path = Path(get_package_prefix(PKG)) / 'lib' / PKG / name
    assert path.is_file() and os.access(path, os.X_OK), f'{path} is not an executable file'
    return path


def test_the_package_and_its_share_folder_are_in_the_ament_index(ament_prefix):
    from ament_index_python.packages import (
        get_package_prefix,
        get_package_share_directory,
        get_packages_with_prefixes,
    )
    assert get_packages_with_prefixes()[PKG] == str(ament_prefix)        # `ros2 pkg list`
    assert Path(get_package_prefix(PKG)) == ament_prefix
    share = Path(get_package_share_directory(PKG))
    assert share == ament_prefix / 'share' / PKG
    assert (share / 'package.xml').read_text() == (ROOT / 'package.xml').read_text()
    assert sorted(p.name for p in (share / 'config').iterdir()) == config_files()
    for name in config_files():
        assert (share / 'config' / name).read_text() == (ROOT / 'config' / name).read_text()
    launch = share / 'launch' / 'elevator.launch.py'       # `ros2 launch` looks there
    assert launch.read_text() == (ROOT / 'launch' / 'elevator.launch.py').read_text()


def test_lib_holds_every_executable_a_colcon_install_has(ament_prefix):
    assert sorted(node_executables()) == sorted(NODES)
    lib = ament_prefix / 'lib' / PKG
    assert sorted(p.name for p in lib.iterdir()) == sorted(['phobos-elevator', *NODES])
    for name in ['phobos-elevator', *NODES]:
        _executable(name)


def test_bin_holds_only_phobos_elevator_of_ours():
    # the installed record (site-packages), not the source tree's egg-info on sys.path
    dist, = importlib.metadata.distributions(name=PKG, path=[sysconfig.get_path('purelib')])
    bin_dir = Path(sysconfig.get_path('scripts')).resolve()
    installed = {Path(dist.locate_file(f)).resolve() for f in dist.files}
    assert {p.name for p in installed if p.parent == bin_dir} == {'phobos-elevator'}
    assert {ep.name for ep in dist.entry_points if ep.group == 'console_scripts'} == {
        'phobos-elevator'}
    assert [n for n in NODES if (bin_dir / n).exists()] == []


def test_each_node_executable_starts_and_refuses_bad_input_in_one_line(ament_prefix, tmp_path):
    """A short run of each node as `ros2 run` starts it.

    It imports, reaches its node, and a bad start-up value ends it with one line naming what was
    wrong and exit status 2.
    """
    taken = tmp_path / 'taken'
    taken.mkdir()
    (taken / 'file').write_text('')
    bad = {name: (['-p', 'm1_kg:=-5.0'], ['m1_kg', 'out of range']) for name in NODES}
    bad['recorder'] = (['-p', f'bag_path:={taken}'], [str(taken), 'not an empty directory'])
    procs = {name: subprocess.Popen([str(_executable(name)), '--ros-args', *args],
                                    env=os.environ.copy(), stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
             for name, (args, _) in bad.items()}
    try:
        for name, proc in procs.items():
            out, err = proc.communicate(timeout=120)
            lines = err.strip().splitlines()
            assert proc.returncode == 2 and len(lines) == 1, f'{name}: {proc.returncode}\n{err}'
            assert all(word in lines[0] for word in bad[name][1]), f'{name}: {lines[0]}'
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert list(taken.iterdir()) == [taken / 'file']


def test_the_cli_in_lib_is_the_one_in_bin(ament_prefix):
    done = subprocess.run([str(_executable('phobos-elevator')), '--help'], capture_output=True,
                          text=True, timeout=60)
    in_bin = subprocess.run([str(Path(sysconfig.get_path('scripts')) / 'phobos-elevator'),
                             '--help'], capture_output=True, text=True, timeout=60)
    assert done.returncode == 0 and done.stdout.startswith('usage: phobos-elevator'), done.stderr
    assert done.stdout == in_bin.stdout


def test_a_rerun_of_the_install_step_replaces_what_an_earlier_one_wrote(tmp_path):
    spec = importlib.util.spec_from_file_location('ament_install',
                                                  ROOT / 'tools' / 'ament_install.py')
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    dist = tool.read_setup()
    first = tool.install(tmp_path, dist)
    stale = tmp_path / 'lib' / PKG / 'old_node'           # from a setup.py of before
    stale.write_text('')
    (tmp_path / 'share' / PKG / 'config' / 'gone.yaml').write_text('')
    assert tool.install(tmp_path, dist) == first
    assert sorted(p.name for p in (tmp_path / 'lib' / PKG).iterdir()) == sorted(
        ['phobos-elevator', *NODES])
    assert sorted(p.name for p in (tmp_path / 'share' / PKG / 'config').iterdir()) == (
        config_files())
    wrapper = (tmp_path / 'lib' / PKG / 'recorder').read_text()
    assert wrapper.startswith(f'#!{sys.executable}\n')
    assert 'from phobos_elevator_ros.nodes.recorder import main' in wrapper
