"""What setup.py declares, read without running it, and a Python without rclpy: shared by tests."""

import ast
from pathlib import Path
import subprocess
import sys

PKG = 'phobos_elevator_ros'
ROOT = Path(__file__).resolve().parent.parent


def node_executables() -> list[str]:
    """Names from setup.py's NODE_EXECUTABLES, read with ast (no import)."""
    tree = ast.parse((ROOT / 'setup.py').read_text())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(
                isinstance(t, ast.Name) and t.id == 'NODE_EXECUTABLES' for t in node.targets):
            return [entry.split('=', 1)[0].strip() for entry in ast.literal_eval(node.value)]
    raise AssertionError('NODE_EXECUTABLES not found in setup.py')


def config_files() -> list[str]:
    """Return the scenario files a ROS install puts in share/<package>/config/."""
    return sorted(p.name for p in (ROOT / 'config').iterdir() if p.is_file())


def run_without_rclpy(code: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run `code` in a fresh interpreter in which any import of rclpy raises ImportError."""
    blocked = 'import sys\nsys.modules["rclpy"] = None\n'
    return subprocess.run([sys.executable, '-c', blocked + code], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT)   # validation/ is importable from the root
