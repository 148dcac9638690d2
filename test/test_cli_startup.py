"""What `phobos-elevator COMMAND` loads before it answers: its own command module, no other.

Each case starts the tool's entry point (`cli.main`) in a fresh interpreter, as the console
script does, asks for the command's help and lists the modules then loaded.
"""

import json
import subprocess
import sys

import pytest

LOADED = """
import json, sys
from phobos_elevator_ros import cli
try:
    cli.main([sys.argv[1], '--help'])
except SystemExit as end:
    status = end.code
print(json.dumps({'status': status, 'modules': sorted(sys.modules)}))
"""
HEAVY = ('numpy', 'numba', 'scipy', 'rclpy', 'matplotlib')


def loaded_by(command: str) -> tuple:
    """Return (exit status, the modules loaded) of `phobos-elevator COMMAND --help`."""
    done = subprocess.run([sys.executable, '-c', LOADED, command], capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    answer = json.loads(done.stdout.splitlines()[-1])
    return answer['status'], set(answer['modules'])


@pytest.mark.parametrize('command', ['replay', 'recover', 'simulate'])
def test_a_command_loads_its_own_module_and_no_other(command):
    status, modules = loaded_by(command)
    assert status == 0
    commands = {name.rpartition('.')[2] for name in modules
                if name.startswith('phobos_elevator_ros.commands.')}
    assert commands == {command}


@pytest.mark.parametrize('command', ['replay', 'recover'])
def test_the_bag_tools_start_without_the_numerical_libraries_or_rclpy(command):
    status, modules = loaded_by(command)
    assert status == 0
    assert not [name for name in HEAVY if name in modules]
