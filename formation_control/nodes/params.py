"""Parameter dataclasses of the ROS nodes (one source of defaults; ROS-free)."""

from __future__ import annotations

from dataclasses import dataclass

from sim_world.params import WorldParams, param_specs, spec

EXECUTORS = ("events", "single")  # rclpy executors a node can spin on
SYNC_MODES = ("timer", "scan", "lockstep")  # when the follower_controller steps


def check_executor(value: str) -> None:
    if value not in EXECUTORS:
        raise ValueError(f"executor must be one of {', '.join(EXECUTORS)}, got '{value}'")


def executor_spec(default: str):
    """A node's rclpy executor. The SingleThreadedExecutor rebuilds its wait set in Python on
    every wake: in the 16-follower real-time trial the recorder took 33 % of a core on it
    (81 % of that in the wait set, py-spy) and 13 % on the EventsExecutor, the simulator 32 and
    27 % (docs/PERFORMANCE.md). The three default to the EventsExecutor; 'single' is there
    should the experimental one misbehave (in session 8 one fresh-clone test run on it failed
    three trial tests, never reproduced since)."""
    return spec(
        default,
        "rclpy executor: 'events' (EventsExecutor, experimental in Jazzy: an event queue in "
        "C++) or 'single' (SingleThreadedExecutor)",
    )


@dataclass(frozen=True)
class SimNodeParams:
    world_seed: int = spec(
        0, "World seed: fixes obstacles, navigator goals and all noise", 0, 2**31 - 1
    )
    steps: int = spec(0, "Steps to run before the node exits (0 = run until shut down)", 0, 10**9)
    executor: str = executor_spec("events")
    mode: str = spec(
        "lockstep",
        "'lockstep' (step when every controller answered) or 'realtime' (10 Hz wall clock)",
    )
    lockstep_deadline_s: float = spec(
        2.0, "Lockstep: wall time to wait for commands before stepping anyway [s]", 0.01, 600.0
    )
    command_interface: str = spec(
        "accel", "Follower commands read: 'accel' (cmd_accel) or 'vel' (cmd_vel)"
    )
    min_scan_subscribers: int = spec(
        1, "Wait until every scan topic has this many subscribers before step 0", 0, 100
    )
    discovery_timeout_s: float = spec(
        60.0, "Give up waiting for the other nodes after this long [s]", 0.1, 3600.0
    )
    wait_for_recorder: bool = spec(
        False,
        "Before step 0, wait for trial_recorder's /trial_recorder/ready (every topic matched)",
    )
    cmd_timeout_s: float = spec(
        0.5,
        "A robot with no command for this long (simulated time) brakes to rest instead of "
        "coasting, as diff_drive_controller's cmd_vel_timeout [s]",
        0.0,
        60.0,
    )
    publish_tf: bool = spec(
        True,
        "Broadcast TF (map -> robot_<i>/odom on /tf_static; robot_<i>/odom -> "
        "robot_<i>/base_link and map -> navigator on /tf), where tf2_msgs is installed",
    )

    def __post_init__(self) -> None:
        check_executor(self.executor)
        if self.mode not in ("lockstep", "realtime"):
            raise ValueError(f"mode must be 'lockstep' or 'realtime', got '{self.mode}'")
        if self.command_interface not in ("accel", "vel"):
            raise ValueError(
                f"command_interface must be 'accel' or 'vel', got '{self.command_interface}'"
            )


@dataclass(frozen=True)
class RecorderNodeParams:
    bag_path: str = spec(
        "",
        "Directory of the rosbag2 bag to write (MCAP); must not exist; empty = "
        "trial_YYYY_MM_DD-HH_MM_SS in the working directory",
    )
    executor: str = executor_spec("events")
    n_followers: int = spec(4, "Followers whose topics are recorded", 1, 32)
    flush_every_s: float = spec(
        0.5,
        "Close the MCAP chunk and flush the file this often (wall clock): a killed recorder "
        "loses at most this much; formation-control bag-repair closes its bag [s]",
        0.05,
        60.0,
    )

    def __post_init__(self) -> None:
        check_executor(self.executor)


@dataclass(frozen=True)
class NavigatorNodeParams:
    world_seed: int = spec(
        0,
        "World seed: random goals and initial heading as the offline world draws them",
        0,
        2**31 - 1,
    )
    goals_xy_m: tuple = spec(
        [],
        "Fixed goals [x0, y0, x1, y1, ...] in map (the world frame) [m]; empty = random from "
        "the seed",
    )


def world_spec(name: str, description: str):
    """A world parameter as a node declares it: ``WorldParams``' default and range (one source),
    the node's own description of what it does with it."""
    default, s = param_specs(WorldParams)[name]
    return spec(default, description, s.min, s.max)


def max_age_spec(description: str):
    """One input's maximum age in the follower_controller: default, range, settable live."""
    return spec(0.5, description, 0.01, 60.0, dynamic=True)


@dataclass(frozen=True)
class ControllerNodeParams:
    robot_index: int = spec(
        0, "This follower's index i (slot and identity in the relative measurements)", 0, 1000
    )
    slot_angles_deg: tuple = spec(
        (0.0, 90.0, 180.0, 270.0),
        "Slot angle theta_j of every follower by robot index, world frame [deg]: this "
        "robot's is entry robot_index; the others estimate e from neighbours while the navigator "
        "is out of range",
    )
    formation_radius_m: float = world_spec(
        "formation_radius_m", "Slot distance from the navigator [m]"
    )
    controller: str = spec(
        "ddpg-stream",
        "A shipped policy (ddpg-stream, ddpg-apf-risk, ddpg-apf-stop, ddpg-exponential), "
        "'stream-controller', 'apf-controller' or 'tracking'",
    )
    model_dir: str = spec(
        "",
        "Model directory (policy.json + actor.onnx) for a ddpg-* controller; "
        "'' = the shipped model",
    )
    actor_runtime: str = spec(
        "onnx",
        "What runs a ddpg-* controller's actor: 'onnx' (ONNX Runtime, actor.onnx) or 'torch' "
        "(the trainer's network from actor.pt; needs torch)",
    )
    avoidance_backend: str = spec(
        "python",
        "Stream avoidance: 'python' (fastest for one robot, ~105 MB RSS), 'numpy' "
        "(the reference) or 'numba' (loads numba: ~220 MB)",
    )
    executor: str = executor_spec("events")
    sync: str = spec(
        "timer",
        "'timer': step every dt_s from the latest input of each kind, whatever their rates and "
        "stamps (a robot's drivers); 'scan': step on every good scan, from the latest of the "
        "others (no timer beating against the lidar's; for a lidar at 1/dt_s, warned "
        "otherwise); 'lockstep': step when scan, odom, "
        "relative and bearings of one stamp have arrived (the simulator's deterministic trial)",
    )
    scan_max_age_s: float = max_age_spec("Stop while the last good scan is older than this [s]")
    odom_max_age_s: float = max_age_spec(
        "Stop while the last good odometry is older than this [s]"
    )
    bearings_max_age_s: float = max_age_spec(
        "Stop while the navigator's last broadcast is older than this [s]"
    )
    relative_max_age_s: float = max_age_spec(
        "Relative measurements older than this are not used (the robot estimates its error "
        "without neighbours) [s]"
    )
    stop_hold_s: float = spec(
        0.0,
        "Publish zero commands for this long after the inputs went stale, then nothing, so a "
        "velocity multiplexer can hand over (twist_mux: more than its timeout); 0 = zeros "
        "until the inputs return [s]",
        0.0,
        1e6,
        dynamic=True,
    )
    cmd_vel_stamped: bool = spec(
        False,
        "Publish cmd_vel as geometry_msgs/TwistStamped (what Jazzy's diff_drive_controller "
        "takes) instead of Twist",
    )
    scan_frame_x_m: float = spec(
        0.0,
        "x of the scan's frame (the lidar) in base_link, forward (the URDF joint's; REP 103): "
        "readings are moved to base_link's origin, where the model's lidar sat [m]",
        -5.0,
        5.0,
    )
    scan_frame_y_m: float = spec(0.0, "y of the scan's frame in base_link, left [m]", -5.0, 5.0)
    scan_frame_yaw_deg: float = spec(
        0.0,
        "Yaw of the scan's frame in base_link, counter-clockwise (180.0 = a lidar mounted "
        "backwards) [deg]",
        -180.0,
        180.0,
    )
    dt_s: float = world_spec(
        "dt_s", "Control period used to integrate accelerations into cmd_vel [s]"
    )
    v_max_mps: float = world_spec("v_max_mps", "Robot maximum speed [m/s]")
    omega_max_radps: float = world_spec("omega_max_radps", "Robot maximum |yaw rate| [rad/s]")
    a_max_mps2: float = world_spec("a_max_mps2", "Robot maximum |acceleration| [m/s^2]")
    beta_max_radps2: float = world_spec(
        "beta_max_radps2", "Robot maximum |angular acceleration| [rad/s^2]"
    )
    connection_zone_m: float = world_spec(
        "connection_zone_m",
        "Range of the relative measurements and the navigator's broadcast; a navigator left "
        "out of a fresh broadcast is taken to be at least this far [m]",
    )
    nav_v_max_mps: float = world_spec(
        "nav_v_max_mps",
        "The navigator's top speed: while no one is heard, the estimate of where it is stays "
        "within this speed times the time since it was last known; set it to at least the real "
        "navigator's (a smaller value leaves a lost robot behind a faster navigator) [m/s]",
    )
    lidar_n_beams: int = world_spec(
        "lidar_n_beams", "Beams the controller resamples every scan to"
    )
    lidar_angle_min_deg: float = world_spec(
        "lidar_angle_min_deg", "Angle of the first resampled beam [deg]"
    )
    lidar_angle_increment_deg: float = world_spec(
        "lidar_angle_increment_deg", "Angle between resampled beams [deg]"
    )
    lidar_range_max_m: float = world_spec(
        "lidar_range_max_m", "Resampled scans ignore returns beyond this [m]"
    )

    def __post_init__(self) -> None:
        from formation_control.avoidance.stream import BACKENDS
        from formation_control.methods import METHODS, RUNTIMES
        from formation_control.policy.models import POLICY_METHODS

        if self.avoidance_backend not in BACKENDS:
            raise ValueError(
                f"avoidance_backend must be one of {', '.join(BACKENDS)}, "
                f"got '{self.avoidance_backend}'"
            )
        if self.sync not in SYNC_MODES:
            raise ValueError(f"sync must be one of {', '.join(SYNC_MODES)}, got '{self.sync}'")
        check_executor(self.executor)
        if self.robot_index >= len(self.slot_angles_deg):
            raise ValueError(
                f"robot_index {self.robot_index} has no entry in slot_angles_deg "
                f"({len(self.slot_angles_deg)} slots)"
            )
        if self.controller not in METHODS:
            raise ValueError(
                f"controller must be one of {', '.join(METHODS)}, got '{self.controller}'"
            )
        if self.model_dir and self.controller not in POLICY_METHODS:
            raise ValueError(
                f"model_dir is for a ddpg-* controller; controller '{self.controller}' has no "
                "model"
            )
        if self.actor_runtime not in RUNTIMES:
            raise ValueError(
                f"actor_runtime must be one of {', '.join(RUNTIMES)}, got '{self.actor_runtime}'"
            )
        if self.actor_runtime != "onnx" and self.controller not in POLICY_METHODS:
            raise ValueError(
                f"actor_runtime is for a ddpg-* controller; controller '{self.controller}' has "
                "no actor"
            )
