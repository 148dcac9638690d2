"""Build the package with colcon in a scratch workspace and check the install tree."""

import os
from pathlib import Path
import shutil
import subprocess
import sys

from package_helpers import config_files, node_executables, PKG, ROOT
import pytest

PKG_ITEMS = ['package.xml', 'setup.py', 'setup.cfg', 'resource', 'config', 'launch', PKG]


@pytest.mark.parametrize('symlink', [False, True], ids=['install', 'symlink-install'])
def test_colcon_build_installs_package(tmp_path, symlink):
    import ament_package  # noqa: F401  -- needed by colcon-ros for ament_python
    import colcon_core  # noqa: F401  -- fail (not skip) if colcon is missing

    src = tmp_path / 'ws' / 'src' / PKG
    src.mkdir(parents=True)
    ignore = shutil.ignore_patterns('__pycache__', '*.egg-info', '*.pyc')
    for item in PKG_ITEMS:
        path = ROOT / item
        if path.is_dir():
            shutil.copytree(path, src / item, ignore=ignore)
        elif path.exists():
            shutil.copy2(path, src / item)

    env = dict(os.environ)
    # Keep colcon's output in the test, and don't let a sourced ROS
    # environment or user defaults leak into the build.
    env['COLCON_HOME'] = str(tmp_path / 'colcon_home')
    env.pop('COLCON_DEFAULTS_FILE', None)
    env.pop('AMENT_PREFIX_PATH', None)
    env.pop('COLCON_PREFIX_PATH', None)
    ws = tmp_path / 'ws'
    proc = subprocess.run(
        [sys.executable, '-m', 'colcon', 'build',
         '--packages-select', PKG, '--event-handlers', 'console_direct+',
         'desktop_notification-', 'status-', 'terminal_title-'] +
        (['--symlink-install'] if symlink else []),
        cwd=ws, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
        text=True, timeout=300)
    out = proc.stdout[-8000:]
    assert proc.returncode == 0, f'colcon build failed:\n{out}'

    inst = ws / 'install' / PKG
    share = inst / 'share' / PKG
    expected_exes = ['phobos-elevator'] + node_executables()
    missing = []
    for exe in expected_exes:
        path = inst / 'lib' / PKG / exe
        if not (path.is_file() and os.access(path, os.X_OK)):
            missing.append(str(path.relative_to(ws)))
    expected_files = [
        share / 'package.xml',
        inst / 'share' / 'ament_index' / 'resource_index' / 'packages' / PKG,
    ]
    expected_files += [share / 'config' / name for name in config_files()]
    expected_files.append(share / 'launch' / 'elevator.launch.py')
    missing += [str(p.relative_to(ws)) for p in expected_files if not p.is_file()]
    assert not missing, ('missing from install tree: ' + ', '.join(missing) +
                         f'\ncolcon output:\n{out}')
    # as ROS does: every executable in lib/<package>/, none in bin/ to shadow a user's PATH
    assert sorted(p.name for p in (inst / 'lib' / PKG).iterdir()) == sorted(expected_exes)
    assert not (inst / 'bin').exists(), sorted(p.name for p in (inst / 'bin').iterdir())
    if symlink:
        return          # the symlinked package resolves to the source tree and its config/
    # the installed core finds its built-in scenarios in share/ (without ament_index_python)
    site = [str(p) for p in inst.glob('lib/python3*/site-packages')]
    found = subprocess.run(
        [sys.executable, '-c', 'from phobos_elevator_ros.core import scenario; '
         'print(scenario.builtin_dir()); print(scenario.__file__)'],
        env={**env, 'PYTHONPATH': os.pathsep.join(site)}, cwd=tmp_path, capture_output=True,
        text=True, timeout=120)
    assert found.returncode == 0, found.stderr[-3000:]
    builtin, module = found.stdout.split()
    assert module.startswith(str(ws)), module            # the workspace's copy, not the venv's
    assert Path(builtin) == share / 'config'
