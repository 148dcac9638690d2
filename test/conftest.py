import os
import random

import pytest

DOMAINS = 101          # ROS domains 1-101 are safe on Linux (0 is left to the user's own graph)


def pytest_configure(config):
    """Choose the run's first ROS domain once, in the process that starts the xdist workers.

    The domain given in ROS_DOMAIN_ID, else a random one; the workers inherit it as
    PHOBOS_TEST_DOMAIN and each takes its own domain from it (`worker_domain`).
    """
    if 'PYTEST_XDIST_WORKER' not in os.environ:
        os.environ.setdefault('PHOBOS_TEST_DOMAIN',
                              os.environ.get('ROS_DOMAIN_ID') or str(random.randint(1, DOMAINS)))


DOMAIN_BLOCK = 4       # domains of one worker: its own, and 3 more for graphs run beside it


def worker_domain(offset: int = 0) -> str:
    """Return a ROS domain of this process: its worker's own (offset 0) or a spare one (1-3).

    Worker gwK's block starts DOMAIN_BLOCK * K after the run's first domain, so that graph
    tests of two workers never meet on one domain (nor in its lock file).
    """
    if not 0 <= offset < DOMAIN_BLOCK:
        raise ValueError(f"offset {offset} outside a worker's block [0, {DOMAIN_BLOCK})")
    first = int(os.environ['PHOBOS_TEST_DOMAIN'])
    worker = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0').removeprefix('gw'))
    return str(1 + (first - 1 + DOMAIN_BLOCK * worker + offset) % DOMAINS)


@pytest.fixture(scope='session', autouse=True)
def ros_test_environment():
    """Isolate ROS traffic of this test run: a domain per worker, Fast DDS, localhost only.

    Set before any rclpy.init(); subprocesses inherit os.environ.
    """
    os.environ['ROS_DOMAIN_ID'] = worker_domain()
    os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
    os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    yield


@pytest.fixture(scope='session')
def classical_run(tmp_path_factory):
    """Run a shortened classical ascent through `launch --processes`, watched by a rclpy tool.

    Return (the launch's CompletedProcess, its bag, {'states', 'clock', 'diagnostics'} the tool
    saw). Recorded once per session for every test that reads a real run's bag.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from graph_helpers import Launch, SHORT_CLASSICAL, UserTool
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    bag = tmp_path_factory.mktemp('graph') / 'bag'
    with UserTool() as tool, Launch(bag, 'classical-ascent', *SHORT_CLASSICAL, '--processes',
                                    '--wait-for-subscribers', '1') as graph:
        seen = {'states': tool.received(JointState, '/elevator/joint_states', 100),
                'clock': tool.received(Clock, '/clock', QoSProfile(
                    depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)),
                'diagnostics': tool.received(DiagnosticArray, '/diagnostics', 100)}
        done = graph.finish(180.0, tool)
    return done, bag, seen


# -- tiers ---------------------------------------------------------------------------------
# Each test file belongs to one tier by its name (the layout mirrors the package):
#   core  test_core_*: the physics, no ROS
#   unit  the package's other modules, alone (bag files, markers, conversions, plots, ...)
#   cli   test_cli_*: the command line in subprocesses
#   graph real nodes in separate processes talking over DDS
# and `slow` marks the tests of the core and unit tiers that take seconds each (listed below,
# each checked to exist), so that `make test-fast` (core and unit, not slow) stays short.
#   package  the package built, installed and its executables started (colcon, ament index)
TIERS = {'test_core_': 'core', 'test_cli_': 'cli', 'test_graph_': 'graph',
         'test_node_parameters': 'graph', 'test_ros_pubsub_roundtrip': 'graph',
         'test_package_colcon_build': 'package', 'test_package_ament_index': 'package'}
SLOW = {
    'test_core_determinism.py::test_two_processes_write_identical_outputs',
    'test_core_lumped_energy.py::test_jacobi_integral_of_the_chain_is_conserved_over_ten_orbits',
    'test_core_lumped_energy.py::test_with_damping_the_jacobi_integral_only_decreases',
    'test_core_lumped_mass.py::test_tether_mass_to_each_node_is_density_times_unstretched_length',
    'test_core_lumped_out_of_plane.py::test_a_chain_started_in_the_plane_stays_in_it_exactly',
    'test_core_lumped_controlled.py::test_stiff_light_controlled_retrieval_is_the_rigid_one',
    'test_core_lumped_controlled.py::test_default_tether_controlled_retrieval_arrives_without_'
    'wind_up_after_slack_minutes',
    'test_core_lumped_rigid_limit.py::test_stiff_light_classical_ascent_has_the_rigid_angles_'
    'and_tensions',
    'test_core_lumped_rigid_limit.py::test_stiff_light_hovering_ascent_has_the_rigid_angles_and_'
    'tensions_once_taut',
    'test_core_properties.py::test_cli_refuses_a_drawn_bad_override',
    'test_bag_recover.py::test_a_killed_recorder_s_bag_is_recovered',
    'test_bag_recover.py::test_a_write_failing_on_a_full_disk_stops_the_recorder_and_leaves_a_'
    'recoverable_bag',
    'test_package_ament_index.py::test_each_node_executable_starts_and_refuses_bad_input_in_one_'
    'line',
    'test_validation.py::test_figure_holds_at_its_stated_tolerance',
    'test_validation.py::test_committed_document_is_the_generators_output',
    'test_validation.py::test_the_document_holds_on_a_generic_cpu',
    # real signals to real processes: the tool and its workers start (3-5 s), then stop (~2 s)
    'test_cli_signals.py::test_sigterm_to_simulate_leaves_no_partial_folder',
    'test_cli_signals.py::test_sigterm_to_sweep_stops_and_reaps_its_workers',
    'test_cli_signals.py::test_two_ctrl_c_to_sweep_do_not_hang_it',
    'test_cli_signals_dask.py::test_a_cluster_without_workers_is_refused_after_the_timeout',
    'test_cli_signals_dask.py::test_the_runs_of_a_lost_only_worker_are_error_rows',
    # the core's rigid and lumped models integrated for a bag of 12 scenes, then drawn
    'test_plot_scene.py::test_the_drawn_strips_end_at_the_recorded_masses',
}


def _tier(filename: str) -> str:
    for prefix, tier in TIERS.items():
        if filename.startswith(prefix):
            return tier
    return 'unit'


# -- parallel runs (make test: pytest-xdist, --dist loadgroup) ----------------------------
# A test file's tests run on one worker, so that its module fixtures are made once; so do all
# the readers of the session's recorded classical run. A test may name a group of its own
# (pytest.mark.xdist_group) to leave its file's worker.
# The groups go out in the order of the collection (--no-loadscope-reorder): the longest first,
# so that no worker is left alone with one at the end.
LONGEST_FIRST = ('test_the_document_holds_on_a_generic_cpu', 'test_validation.py', 'classical_run')


def _group(item) -> str:
    return 'classical_run' if 'classical_run' in item.fixturenames else item.path.name


def _rank(item) -> int:
    marker = item.get_closest_marker('xdist_group')
    names = (item.originalname, item.path.name, marker.args[0] if marker else '')
    ranks = [k for k, name in enumerate(LONGEST_FIRST) if name in names]
    graph = _tier(item.path.name) == 'graph'
    return ranks[0] if ranks else len(LONGEST_FIRST) + (0 if graph else 1)


@pytest.hookimpl(tryfirst=True)         # before -m and -k deselect by these marks
def pytest_collection_modifyitems(config, items):
    found = set()
    for item in items:
        filename = item.path.name
        item.add_marker(getattr(pytest.mark, _tier(filename)))
        if item.get_closest_marker('xdist_group') is None:
            item.add_marker(pytest.mark.xdist_group(_group(item)))
        key = f'{filename}::{item.originalname}'
        if key in SLOW:
            item.add_marker(pytest.mark.slow)
            found.add(key)
    items.sort(key=_rank)                # stable: each file's own order kept
    if any('::' in arg for arg in config.args):
        return                           # single tests chosen: the rest of a file is absent
    collected = {item.path.name for item in items}
    stale = {key for key in SLOW - found if key.split('::')[0] in collected}
    if stale:
        raise pytest.UsageError(f'conftest SLOW names tests that do not exist: {sorted(stale)}')
