"""Give this Python environment's prefix the ROS layout a colcon install gives a workspace.

    .venv/bin/python tools/ament_install.py          # run by `make install`

`pip install -e .` builds a PEP 660 editable wheel, which has no place for setup.py's
data_files nor for scripts outside bin/ (setup.cfg's script_dir). This script adds them to
`sys.prefix`, from setup.py itself (`distutils.core.run_setup`, as colcon reads a package):

- share/ament_index/resource_index/packages/phobos_elevator_ros, share/phobos_elevator_ros/
  (package.xml, config/, launch/): every data file, as a symlink into the checkout (the install is
  editable, as with `colcon build --symlink-install`);
- lib/phobos_elevator_ros/<name> for every console script of a ROS build (the nodes and
  phobos-elevator): a wrapper calling its entry point with this Python.

With AMENT_PREFIX_PATH including the prefix, `ros2 run phobos_elevator_ros <node>` and
`ros2 pkg list` find the package. A rerun replaces what an earlier one wrote.
"""

from distutils.core import run_setup
import os
from pathlib import Path
import shutil
import sys

import setuptools  # noqa: F401  -- makes `distutils` setuptools' own (Python >= 3.12 has none)

ROOT = Path(__file__).resolve().parent.parent

WRAPPER = """#!{python}
# {name}: written by tools/ament_install.py (make install)
import sys

from {module} import {function}

if __name__ == '__main__':
    sys.exit({function}())
"""


def read_setup(root: Path = ROOT):
    """Return the Distribution setup.py describes for a ROS build (no command run)."""
    cwd = os.getcwd()
    os.chdir(root)                    # setup.py globs config/ relative to its folder
    try:
        return run_setup(str(root / 'setup.py'), script_args=[], stop_after='init')
    finally:
        os.chdir(cwd)


def console_scripts(dist) -> dict:
    """{name: (module, function)} of the console scripts."""
    scripts = {}
    for spec in dist.entry_points['console_scripts']:
        name, target = (part.strip() for part in spec.split('=', 1))
        module, function = target.split(':')
        scripts[name] = (module, function)
    return scripts


def install(prefix: Path, dist, root: Path = ROOT) -> list[Path]:
    """Write the package's data files and executables under `prefix`; returns what it wrote."""
    package = dist.get_name()
    lib = prefix / 'lib' / package
    for owned in (prefix / 'share' / package, lib):
        shutil.rmtree(owned, ignore_errors=True)
    written = []
    for folder, files in dist.data_files:
        for name in files:
            target = prefix / folder / Path(name).name
            target.parent.mkdir(parents=True, exist_ok=True)
            target.unlink(missing_ok=True)
            target.symlink_to(root / name)
            written.append(target)
    lib.mkdir(parents=True)
    for name, (module, function) in console_scripts(dist).items():
        target = lib / name
        target.write_text(WRAPPER.format(python=sys.executable, name=name, module=module,
                                         function=function))
        target.chmod(0o755)
        written.append(target)
    return written


def main() -> int:
    prefix = Path(sys.prefix)
    written = install(prefix, read_setup())
    print(f'ament_install: {len(written)} files under {prefix} '
          f'(AMENT_PREFIX_PATH={prefix} for the ros2 tools)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
