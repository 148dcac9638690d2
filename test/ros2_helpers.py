"""The real ROS 2 tools for the tests: the venv's `ros2` and `ros2 launch` of the package.

The tools are the wheels of the shared ros2-tools folder (its README), installed into the venv
running the tests when it lacks them (`tools_environment`); a test module using them skips with
`SKIP_WITHOUT_TOOLS` where that folder is absent.
"""

import importlib.util
import os
from pathlib import Path
import re
import signal
import site
import subprocess
import sys
import sysconfig

from conftest import worker_domain
import pytest

ROOT = Path(__file__).resolve().parents[1]
PKG = 'phobos_elevator_ros'
TOOLS = next((path for path in (ROOT.parent / 'shared' / 'ros2-tools',
                                Path('/work/shared/ros2-tools')) if (path / 'install').is_file()),
             None)
SKIP_WITHOUT_TOOLS = pytest.mark.skipif(
    TOOLS is None, reason='the real ROS 2 tools are not here (../shared/ros2-tools, the wheels '
                          'of ros2cli and ros2 launch: not on PyPI)')
VENV = Path(sys.prefix)
ROS2 = VENV / 'bin' / 'ros2'
RUN_TIMEOUT_S = 300.0


def tools_environment() -> dict:
    """Return the environment of the venv's ros2 tools, installed from TOOLS if missing."""
    if sys.prefix == sys.base_prefix:
        pytest.skip('the tests do not run in a venv: the ros2 tools are installed into one')
    if not (VENV / 'share' / 'ament_index' / 'resource_index' / 'packages' / PKG).is_file():
        pytest.skip(f'{PKG} has no ament index entry in {VENV} (make install)')
    if not ROS2.is_file() or importlib.util.find_spec('launch_ros') is None:
        subprocess.run([str(TOOLS / 'install'), str(VENV)], check=True, capture_output=True,
                       timeout=600)
        # the install's .pth files (the composition_interfaces stub) for this process too
        site.addsitedir(sysconfig.get_path('purelib'))
        importlib.invalidate_caches()
    return {**os.environ, 'AMENT_PREFIX_PATH': str(VENV), 'MPLBACKEND': 'Agg',
            'PYTHONUNBUFFERED': '1'}


class Ros2Launch:
    """`ros2 launch phobos_elevator_ros elevator.launch.py ARG:=VALUE...` in its own process.

    On the worker's domain + offset (conftest.worker_domain); its output (stdout and stderr
    together) in LOG.
    """

    def __init__(self, env, log: Path, offset: int, **arguments):
        self.log = log
        self._out = open(log, 'w')
        self.process = subprocess.Popen(
            [str(ROS2), 'launch', PKG, 'elevator.launch.py',
             *(f'{name}:={value}' for name, value in arguments.items())],
            stdout=self._out, stderr=subprocess.STDOUT, text=True,
            env={**env, 'ROS_DOMAIN_ID': worker_domain(offset)}, start_new_session=True)

    def output(self) -> str:
        return self.log.read_text()

    def finish(self, timeout=RUN_TIMEOUT_S) -> tuple[int, str]:
        """Wait for the launch to end by itself: (its exit status, its output)."""
        try:
            self.process.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail(f'ros2 launch did not end by itself within {timeout:g} s: '
                        f'{self.output()[-3000:]}')
        return self.process.returncode, self.output()

    def close(self):
        if self.process.poll() is None:       # what a failed test left running
            os.killpg(self.process.pid, signal.SIGINT)
            try:
                self.process.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(self.process.pid, signal.SIGKILL)
                self.process.wait()
        self._out.close()


def ended_cleanly(output: str, executables) -> None:
    """Each node's process finished by itself or on the launch's SIGINT, with status 0."""
    for executable in executables:
        assert re.search(rf'\[{executable}-\d+\]: process has finished cleanly', output), \
            (executable, output[-3000:])
