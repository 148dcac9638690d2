"""Shared helpers of the tests that run the package's processes and talk to them over DDS.

In subprocesses: `phobos-elevator launch` (`launch`, `Launch`), the recorder node
(`recorder_process`) and the examples (`example_process`); in this process: a user's rclpy tool
(`UserTool`) and a reel controller answering the joint states (`ScriptedController`). Every wait
here is on an event (a matched reader, a message received, a line printed, a file written) with
a generous timeout that fails naming what did not happen; none is a sleep deciding a pass.
"""

import contextlib
import os
from pathlib import Path
import subprocess
import sys
import threading
import time

from phobos_elevator_ros import interfaces as ifc
from phobos_elevator_ros.nodes import conversions as conv
from phobos_elevator_ros.nodes.qos import qos_profile
import rclpy
import rclpy.context
import rclpy.executors
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from trajectory_msgs.msg import JointTrajectory

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / 'examples'
TOOL = [sys.executable, '-m', 'phobos_elevator_ros.cli']
SHORT_CLASSICAL = ['--set', 'reel_target_m=3000.0']


def wait_for(condition, timeout, what, poll_s=0.05):
    """Poll condition() until it is true; AssertionError naming `what` after timeout seconds.

    poll_s only sets how soon the event is noticed: the pass is decided by condition().
    """
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'timed out after {timeout:g} s waiting for {what}'
        time.sleep(poll_s)


def launch(bag, *args, timeout=180):
    """`phobos-elevator launch ... --bag BAG` in its own process; returns CompletedProcess."""
    return subprocess.run([*TOOL, 'launch', *args, '--bag', str(bag)], capture_output=True,
                          text=True, timeout=timeout, env={**os.environ, 'MPLBACKEND': 'Agg'})


class Launch:
    """`phobos-elevator launch ... --bag BAG` running in its own process while the test acts.

    Its output in files beside the bag (readable at any time); a context manager that kills the
    launch if it is still running at the end.
    """

    def __init__(self, bag, *args, env=None):
        self.paths = (Path(f'{bag}.stdout'), Path(f'{bag}.stderr'))
        self._files = [open(path, 'w') for path in self.paths]
        self.process = subprocess.Popen(
            [*TOOL, 'launch', *args, '--bag', str(bag)], text=True, stdout=self._files[0],
            stderr=self._files[1], env={**(os.environ if env is None else env),
                                        'MPLBACKEND': 'Agg'})

    @property
    def pid(self) -> int:
        return self.process.pid

    def output(self) -> tuple:
        """(stdout, stderr) printed so far."""
        return tuple(path.read_text() for path in self.paths)

    def wait_until(self, condition, timeout=60.0, what='the condition', tool=None, poll_s=0.05):
        """Wait until condition() holds; fail at once if the launch ends first.

        Spinning `tool` meanwhile, if given, else polling every poll_s; the failure carries the
        launch's output.
        """
        def check():
            assert self.process.poll() is None, \
                f'the launch ended (status {self.process.returncode}) before {what}: ' \
                f'{self.output()[1][-3000:]}'
            return condition()
        if tool is None:
            wait_for(check, timeout, what, poll_s)
        else:
            tool.wait(check, timeout, what)

    def finish(self, timeout=180.0, tool=None) -> subprocess.CompletedProcess:
        """Wait for the launch to end (spinning `tool` meanwhile, if given).

        Its exit status and output.
        """
        def ended():
            return self.process.poll() is not None
        what = 'the launch to end'
        if tool is None:
            wait_for(ended, timeout, what)
        else:
            tool.wait(ended, timeout, what)
        return subprocess.CompletedProcess(self.process.args, self.process.returncode,
                                           *self.output())

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        if self.process.poll() is None:
            self.process.kill()
            self.process.wait()
        for stream in self._files:
            stream.close()


@contextlib.contextmanager
def _process(log, argv, **popen):
    """ARGV in its own process, its output in the file LOG.

    Yields its Popen (`.log`: LOG), killed at the end if still running.
    """
    with open(log, 'w') as out:
        proc = subprocess.Popen(argv, stdout=out, stderr=subprocess.STDOUT,
                                env=dict(os.environ), **popen)
        proc.log = log
        try:
            yield proc
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def recorder_process(bag, *parameters, log=None):
    """Return the recorder node in its own process recording into BAG.

    With `-p NAME:=VALUE` for each of parameters; yields its Popen (`.log`: the file of its output,
    default BAG.log), killed at the end if still running.
    """
    return _process(Path(f'{bag}.log' if log is None else log),
                    [sys.executable, '-m', 'phobos_elevator_ros.nodes.recorder', '--ros-args',
                     '-p', f'bag_path:={bag}', *(arg for p in parameters for arg in ('-p', p))])


def example_process(log, script, *args):
    """examples/SCRIPT ARGS in its own process from the repository's root, its output in log.

    Yields its Popen, killed at the end if still running.
    """
    return _process(log, [sys.executable, str(EXAMPLES / script), *args], cwd=ROOT)


def raw_messages(bag, topic):
    """(log_time, data bytes) of one topic, straight from the MCAP file."""
    from mcap.reader import make_reader
    path = next(bag.glob('*.mcap'))
    with open(path, 'rb') as stream:
        reader = make_reader(stream, validate_crcs=True)
        return [(m.log_time, m.data) for _, c, m in reader.iter_messages(topics=[topic])]


def flushed_messages(path, topics) -> dict:
    """{topic: [(log_time, data bytes)]} of an MCAP file that a recorder is still writing.

    The messages of the chunks flushed so far, read sequentially up to where the file ends.
    """
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader
    found = {topic: [] for topic in topics}
    channels = {}
    try:
        with open(path, 'rb') as stream:
            for record in StreamReader(stream, validate_crcs=True).records:
                if isinstance(record, Channel) and record.topic in found:
                    channels[record.id] = record.topic
                elif isinstance(record, Message) and record.channel_id in channels:
                    found[channels[record.channel_id]].append((record.log_time, record.data))
    except Exception:       # no file yet, or the end of it: a record or chunk not yet whole
        pass
    return found


class UserTool:
    """A plain rclpy node in this process.

    As a user's tool on the test's domain (in a context of its own); a context manager that
    destroys it.
    """

    def __init__(self, name='user_tool'):
        self.context = rclpy.context.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = rclpy.executors.SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def received(self, msg_type, topic, qos=qos_profile(ifc.RELIABLE), with_info=False) -> list:
        """Subscribe to topic: return the list its messages (or (message, info dict)) go to."""
        messages = []
        callback = (lambda msg, info: messages.append((msg, info))) if with_info \
            else messages.append
        self.node.create_subscription(msg_type, topic, callback, qos)
        return messages

    def wait(self, condition, timeout=60.0, what='the condition'):
        """Spin until condition() holds; AssertionError naming `what` after timeout seconds."""
        deadline = time.monotonic() + timeout
        while not condition():
            assert time.monotonic() < deadline, \
                f'timed out after {timeout:g} s waiting for {what}'
            self.executor.spin_once(timeout_sec=0.05)

    def call(self, future, timeout=30.0, what='the call'):
        """Spin until a service or parameter call's future is done; its result."""
        self.wait(future.done, timeout, what)
        return future.result()

    def wait_until_recorded(self, path, publish, accept, recorder, timeout=30.0):
        """Call publish() until the recorder's file holds an accepted message of each topic.

        For each topic of accept, the file at path must hold a flushed message that
        accept[topic](log_time, data) takes: the proof that the recorder's
        subscription has matched this process's publisher. A matched count on this side is not (DDS
        matches each side on its own), so messages sent then may still be lost. The recorder
        flushes every FLUSH_PERIOD_S.
        """
        calls = [0]

        def recorded():
            assert recorder.poll() is None, recorder.log.read_text()[-3000:]
            publish()
            calls[0] += 1
            if calls[0] % 5:            # the file is read every fifth publish, ~4 times a second
                return False
            flushed = flushed_messages(path, accept)
            return all(any(accept[topic](t, data) for t, data in flushed[topic])
                       for topic in accept)
        self.wait(recorded, timeout, f'the recorder to write {sorted(accept)} to {path}')

    @contextlib.contextmanager
    def spinning(self):
        """Spin in a thread of this process while the block runs (a launch in the foreground)."""
        stop = threading.Event()

        def spin():
            while not stop.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        thread = threading.Thread(target=spin, name=f'{self.node.get_name()} spin')
        thread.start()
        try:
            yield self
        finally:
            stop.set()
            thread.join()

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class ScriptedController(UserTool):
    """A reel controller in this process, written against the topic contract as a user's.

    The joint state at each control instant t_k = k T_c is answered with the scenario's law for
    [t_k, t_k + T_c] on /elevator/reel_command, or with the commands faults[k](self, t_k) returns
    instead (the faults a test provokes); at the law's end it latches /elevator/maneuver_complete.
    `with c, c.spinning(): launch(..., '--no-controller')`.
    """

    def __init__(self, scenario_name, values, faults=None, name='scripted_controller'):
        from phobos_elevator_ros.core import scenario
        from phobos_elevator_ros.core.rigid import simulation
        super().__init__(name)
        s = scenario.load(scenario_name, values)
        _, self.law = simulation.build_elevator(s)
        self.period_ns = s.control_period_ns
        self.joint = ifc.TETHER1_LENGTH if s.configuration == 'classical' else ifc.TETHER2_LENGTH
        self.faults = faults or {}
        self.commands = self.node.create_publisher(JointTrajectory, ifc.REEL_COMMAND,
                                                   qos_profile(ifc.RELIABLE))
        self.complete = self.node.create_publisher(Bool, ifc.MANEUVER_COMPLETE,
                                                   qos_profile(ifc.LATCHED))
        self.node.create_subscription(JointState, ifc.JOINT_STATES, self.state_callback,
                                      qos_profile(ifc.RELIABLE))

    def command(self, t_ns: int) -> JointTrajectory:
        """Return the law's command for the control period from t_ns."""
        return conv.reel_command(t_ns, self.joint, self.law.command_points(
            t_ns / 1e9, (t_ns + self.period_ns) / 1e9))

    def state_callback(self, msg: JointState):
        t_ns = conv.to_ns(msg.header.stamp)
        if t_ns % self.period_ns:
            return
        k = t_ns // self.period_ns
        if k in self.faults:
            for command in self.faults[k](self, t_ns):
                self.commands.publish(command)
        elif t_ns / 1e9 >= self.law.t_end:
            self.complete.publish(Bool(data=True))
        else:
            self.commands.publish(self.command(t_ns))
