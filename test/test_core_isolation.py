"""The physics core never imports ROS: it runs where rclpy is absent."""

from package_helpers import run_without_rclpy


def test_core_imports_and_runs_without_rclpy():
    code = (
        'from phobos_elevator_ros.core import scenario\n'
        'from phobos_elevator_ros.core.run import simulate\n'
        'r = simulate(scenario.from_parameters({"reel_target_m": 3000.0}))\n'
        'assert r.summary["termination"]["reason"] == "completed"\n'
        'bad = [m for m in sys.modules if m.split(".")[0] in ("rclpy", "rosidl_runtime_py")]\n'
        'print("ros modules:", [m for m in bad if sys.modules[m] is not None])\n'
    )
    out = run_without_rclpy(code, timeout=120)
    assert out.returncode == 0, out.stderr
    assert 'ros modules: []' in out.stdout
