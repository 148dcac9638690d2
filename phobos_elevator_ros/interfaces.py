"""The graph's topic contract in one place: names, types, QoS, joint names and frames.

Plain data, no rclpy: tools without ROS import it (the bag readers, a summary). The nodes
layer turns a `Qos` into an rclpy QoSProfile and a type name into its message class
(`nodes.qos`). Units follow REP 103: metres, seconds, radians, newtons. Every stamp is sim
time.
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class Qos:
    """A topic's QoS.

    History keep last `depth`; reliable or best effort; transient local (latched) or volatile.
    """

    depth: int
    reliable: bool = True
    transient_local: bool = False


@dataclass(frozen=True)
class Topic:
    """A topic's message type (`pkg/msg/Type`) and QoS."""

    type: str
    qos: Qos


# topics
CLOCK = '/clock'
JOINT_STATES = '/elevator/joint_states'
POSITIONS = '/elevator/positions'
TETHER_NODES = '/elevator/tether/nodes'        # lumped tether: every node's position
TETHER_ELEMENTS = '/elevator/tether/elements'  # lumped tether: element lengths, tensions
MARKERS = '/elevator/markers'
TF = '/tf'                               # mars_inertial > phobos_fixed > MASS_FRAMES
REEL_COMMAND = '/elevator/reel_command'
DIAGNOSTICS = '/diagnostics'
MANEUVER_COMPLETE = '/elevator/maneuver_complete'
TERMINATION = '/elevator/termination'   # its message: the reason the run ended
RELEASE_STATE = '/elevator/release_state'
SEPARATION_STATUS = '/separation/status'
SCENARIO = '/elevator/scenario'          # latched YAML of the run's parameters
PROBE_ODOMETRY = '/probe/odometry'
PROBE_PATH = '/probe/path'
PROBE_OUTCOME = '/probe/outcome'

# termination reasons that are a failure of the run, not an end the physics or the scenario
# gives (completed, slack, phobos_impact, ...): `launch` and a lone elevator_dynamics exit 1
FAILED_TERMINATIONS = ('command_timeout', 'integration_error', 'recording_failed',
                       'node_failed', 'timeout', 'graph_conflict', 'startup_timeout')

# services
RELEASE_SERVICE = '/separation/release'

# node names of the graph, all prefixed `phobos_` (the executables keep the short names)
DYNAMICS_NODE = 'phobos_elevator_dynamics'
CONTROLLER_NODE = 'phobos_climber_controller'
SEPARATION_NODE = 'phobos_separation'
PROBE_NODE = 'phobos_probe_propagator'
RECORDER_NODE = 'phobos_recorder'
LAUNCHER_PREFIX = 'phobos_launcher_'     # + start time in ms + '_' + pid

# joints of /elevator/joint_states: angles (position rad, velocity rad/s) and lengths
# (position m, velocity m/s, effort = tension N)
TETHER1_ANGLE = 'tether1_angle'
TETHER2_ANGLE = 'tether2_angle'
TETHER1_LENGTH = 'tether1_length'
TETHER2_LENGTH = 'tether2_length'
JOINTS = (TETHER1_ANGLE, TETHER2_ANGLE, TETHER1_LENGTH, TETHER2_LENGTH)

# frames
PHOBOS_FIXED = 'phobos_fixed'      # origin Phobos's centre, x from Mars towards Phobos, z normal
MARS_INERTIAL = 'mars_inertial'    # origin Mars's centre, non-rotating, x to Phobos's periapsis
PROBE_FRAME = 'probe'
MASS_FRAMES = ('tether1_mass', 'tether2_mass')

# separation status frame_id values
ATTACHED = 'attached'
RELEASE = 'release'

# keep last 1000: a reader (the recorder) may fall that far behind a lockstep run before a
# message is lost (100 was seen to lose one under load)
RELIABLE = Qos(depth=1000)
LATCHED = Qos(depth=1, transient_local=True)
# /clock: reliable publisher (as ros_gz_bridge), matched by rclpy's best-effort sim-time reader
CLOCK_QOS = Qos(depth=1000)

# every topic of the graph: the recorder subscribes to them all from its start
TOPICS = {
    CLOCK: Topic('rosgraph_msgs/msg/Clock', CLOCK_QOS),
    JOINT_STATES: Topic('sensor_msgs/msg/JointState', RELIABLE),
    POSITIONS: Topic('geometry_msgs/msg/PoseArray', RELIABLE),
    TETHER_NODES: Topic('geometry_msgs/msg/PoseArray', RELIABLE),
    TETHER_ELEMENTS: Topic('sensor_msgs/msg/JointState', RELIABLE),
    MARKERS: Topic('visualization_msgs/msg/MarkerArray', RELIABLE),
    TF: Topic('tf2_msgs/msg/TFMessage', RELIABLE),
    DIAGNOSTICS: Topic('diagnostic_msgs/msg/DiagnosticArray', RELIABLE),
    REEL_COMMAND: Topic('trajectory_msgs/msg/JointTrajectory', RELIABLE),
    SEPARATION_STATUS: Topic('std_msgs/msg/Header', RELIABLE),
    MANEUVER_COMPLETE: Topic('std_msgs/msg/Bool', LATCHED),
    TERMINATION: Topic('diagnostic_msgs/msg/DiagnosticStatus', LATCHED),
    RELEASE_STATE: Topic('nav_msgs/msg/Odometry', LATCHED),
    SCENARIO: Topic('std_msgs/msg/String', LATCHED),
    PROBE_ODOMETRY: Topic('nav_msgs/msg/Odometry', RELIABLE),
    PROBE_PATH: Topic('nav_msgs/msg/Path', LATCHED),
    PROBE_OUTCOME: Topic('diagnostic_msgs/msg/DiagnosticStatus', LATCHED),
}
