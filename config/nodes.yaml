# ROS 2 parameters of every awoisv_ros node (load with --ros-args --params-file config/nodes.yaml).
# Generated from the nodes' declarations by `python tools/param_tables.py --write`: edit the PARAMS
# tables in awoisv_ros/nodes/, not this file (the test suite checks that the two agree).
# The controller parameters of mpc_solver are in config/mpc.yaml (shared with the ROS-free core).
# Units in brackets; every parameter is declared with this type and default in the node's PARAMS table.
# Fault injection (every node; all off): awoisv_ros/faults, docs/ros.md "Fault injection". Set these
# per node (e.g. plant_simulator: fault_delay: 0.2 delays /odom) to test the chain's safety rules.
/**:
  ros__parameters:
    fault_seed: 0                            # [-] seed of the fault RNG (same seed, same faults)
    fault_topics: ["*"]                      # [-] topics of this node the topic faults apply to (* = all but /diagnostics)
    fault_start: 0.0                         # [s] topic and CAN faults begin this long after the first message or frame (steady clock)
    fault_drop_rate: 0.0                     # [-] probability that a published message is dropped
    fault_delay: 0.0                         # [s] added delay of every published message (steady clock)
    fault_jitter: 0.0                        # [s] extra delay drawn uniformly from [0, fault_jitter]
    fault_stall_period: 0.0                  # [s] every this long the publisher stalls (0 = never)
    fault_stall_duration: 0.0                # [s] length of a stall: nothing is published meanwhile
    fault_stamp_offset: 0.0                  # [s] added to header.stamp of the faulted messages (> 0: from the future, < 0: from the past)
    fault_stamp_offset_count: 0              # [messages] messages per topic that get the stamp offset (0 = every message)
    can_fault_loss_rate: 0.0                 # [-] probability that a CAN frame this node sends is lost
    can_fault_corrupt_rate: 0.0              # [-] probability that a CAN frame this node sends has one payload bit flipped
path_preprocessor:
  ros__parameters:
    scenario: case3                          # [-] scenario name (config/scenarios) or scenario YAML file
    speed: 0.0                               # [m/s] peak target speed override (0: the scenario's own)
    path_source: scenario                    # [-] scenario | topic (nav_msgs/Path on /awoisv/path_input)
    topic_path_speed: 2.0                    # [m/s] constant reference speed of a path taken from the topic
    horizon: 20                              # [stages] MPC horizon N; must equal mpc_solver.horizon
    mpc_period: 0.25                         # [s] spacing of the MPC stages; must equal mpc_solver.mpc_period
    control_period: 0.02                     # [s] odometry period (time base of the watchdog)
    watchdog_periods: 3                      # [periods] odometry older than this -> ERROR diagnostic
    duration: 0.0                            # [s] report 'finished' after this time from the first odometry (0: the scenario's stop rule only)
    frame_id: odom                           # [-] frame of /odom and of /awoisv/reference_path
    path_publish_spacing: 0.5                # [m] pose spacing of /awoisv/reference_path
    search_window: 5.0                       # [m] half-width of the projection search around the previous s
    diagnostics_period: 0.5                  # [s] period of the /diagnostics status
    stats_file: ""                           # [-] real time: write the odometry receive times (JSON) here at shutdown ('' = off)
    max_path_poses: 20000                    # [poses] refuse a /awoisv/path_input Path with more poses
    max_stamp_future: 0.5                    # [s] refuse input stamped further ahead of the node clock (diagnosed)
    max_stamp_age: 2.0                       # [s] refuse input stamped further behind the node clock (diagnosed)
mpc_solver:
  ros__parameters:
    vehicle_file: ""                         # [-] vehicle YAML ('' = config/vehicle_4axle.yaml)
    watchdog_periods: 3                      # [periods] inputs older than this -> safe stop + ERROR
    rearm_periods: 5                         # [periods] after a stale trip: fresh watchdog checks in a row before stepping again
    rearm_max_periods: 50                    # [periods] a trip within rearm_window of the last recovery doubles the re-arm run, up to this
    rearm_window: 1.0                        # [s] trips closer than this to the last recovery escalate the re-arm run
    accel_limit: 1.0                         # [m/s^2] acceleration limit sent with the speed set-point
    diagnostics_period: 0.5                  # [s] period of the /diagnostics status
    stats_file: ""                           # [-] real time: write the reference horizon receive times (JSON) here at shutdown ('' = off)
    max_stamp_future: 0.5                    # [s] refuse input stamped further ahead of the node clock (diagnosed)
    max_stamp_age: 2.0                       # [s] refuse input stamped further behind the node clock (diagnosed)
wheel_angles:
  ros__parameters:
    vehicle_file: ""                         # [-] vehicle YAML ('' = config/vehicle_4axle.yaml)
    control_period: 0.02                     # [s] command period (watchdog time base)
    angle_limit: 1.5707963267948966          # [rad] wheel angle range +-angle_limit (at most pi/2)
    steer_rate_max: 0.0                      # [rad/s] wheel steering-rate limit (0: the vehicle's steer_rate_max)
    hold_at_standstill: true                 # [-] hold the wheel angles at standstill with no motion demanded
    standstill_speed: 0.05                   # [m/s] |v| and |set-point| below this count as standstill
    watchdog_periods: 3                      # [periods] steer_cmd older than this -> ERROR diagnostic
    diagnostics_period: 0.5                  # [s] period of the /diagnostics status
    stats_file: ""                           # [-] real time: write the steer_cmd receive times (JSON) here at shutdown ('' = off)
    max_stamp_future: 0.5                    # [s] refuse input stamped further ahead of the node clock (diagnosed)
    max_stamp_age: 2.0                       # [s] refuse input stamped further behind the node clock (diagnosed)
can_bridge:
  ros__parameters:
    vehicle_file: ""                         # [-] vehicle YAML ('' = config/vehicle_4axle.yaml)
    can_interface: virtual                   # [-] python-can interface: virtual | socketcan | udp_multicast
    can_channel: awoisv                      # [-] bus channel: virtual name, socketcan device (vcan0) or IPv4 group
    can_bitrate: 500000                      # [bit/s] nominal bit rate
    control_period: 0.02                     # [s] command period (watchdog time base)
    watchdog_periods: 3                      # [periods] commands older than this -> SafeStopReq + ERROR
    # [periods] after a stale trip: fresh wheel commands in a row before driving again (SafeStopReq with the held angles until then)
    rearm_periods: 5
    rearm_max_periods: 50                    # [periods] a trip within rearm_window of the last recovery doubles the re-arm run, up to this
    rearm_window: 1.0                        # [s] trips closer than this to the last recovery escalate the re-arm run
    safe_deceleration: 2.0                   # [m/s^2] AccelLimit sent with a bridge-initiated safe stop
    can_security: none                       # [-] command frames: none (awoisv.dbc) | secoc (awoisv_secoc.dbc, MAC)
    can_key_file: ""                         # [-] AES-128 key file (32 hex digits) for can_security secoc
    max_rx_frames: 64                        # [frames] bus frames read per period at most (a flood beyond is reported)
    send_timeout: 0.01                       # [s] bound on each bus.send
    stats_file: ""                           # [-] write latency samples (JSON) here at shutdown ('' = off)
    diagnostics_period: 0.5                  # [s] period of the /diagnostics status
plant_simulator:
  ros__parameters:
    scenario: case3                          # [-] scenario whose initial state the plant starts in
    speed: 0.0                               # [m/s] peak target speed override of the scenario (0: its own)
    vehicle_file: ""                         # [-] vehicle YAML ('' = config/vehicle_4axle.yaml)
    plant_file: ""                           # [-] plant YAML ('' = config/plant.yaml)
    time_mode: sim                           # [-] sim (lock-step, publishes /clock) | realtime (wall-clock 50 Hz)
    control_period: 0.02                     # [s] plant step = control period
    command_source: can                      # [-] can (SteeringEcu on the bus) | topic (wheel_cmd/speed_cmd)
    can_interface: virtual                   # [-] python-can interface: virtual | socketcan | udp_multicast
    can_channel: awoisv                      # [-] bus channel: virtual name, socketcan device (vcan0) or IPv4 group
    can_bitrate: 500000                      # [bit/s] nominal bit rate
    ecu_timeout_periods: 3                   # [periods] ECU timeout: no complete command for this long -> safe state
    ecu_safe_deceleration: 2.0               # [m/s^2] deceleration of the ECU safe state
    ecu_rearm_cycles: 5                      # [cycles] ECU: consecutive complete cycles needed to leave a timeout
    can_security: none                       # [-] command frames: none (awoisv.dbc) | secoc (awoisv_secoc.dbc, MAC)
    can_key_file: ""                         # [-] AES-128 key file (32 hex digits) for can_security secoc
    status_period: 0.1                       # [s] EcuStatus heartbeat period on the bus
    lockstep_timeout: 0.5                    # [s (wall)] sim mode: wait this long for a period's command, then count the period as dropped
    startup_timeout: 30.0                    # [s (wall)] wait at most this long for wait_for_topics (0: start at once)
    # [-] topics that need a publisher and subscribers before the run starts
    wait_for_topics: [/awoisv/reference_horizon, /awoisv/steer_cmd, /awoisv/speed_cmd, /awoisv/wheel_cmd]
    # [-] DDS subscribers each wait_for_topics topic needs before the run starts (the HIL runner: 2 when the tracker's nodes are separate processes, node and recorder)
    min_topic_subscribers: 1
    # [-] also wait until the recorder reports (/diagnostics, matched_topics) that it has matched a publisher of each wait_for_topics topic (the HIL runner: true, so the bag holds them from the first period)
    wait_for_recorder: false
    min_odom_subscribers: 1                  # [-] subscribers /odom needs before the run starts
    min_clock_subscribers: 0                 # [-] sim mode: subscribers /clock needs before the run starts (the sim-time nodes)
    # [-] subscribers /awoisv/ground_truth needs before the run starts (the recorder, so the bag holds the truth from the first period)
    min_ground_truth_subscribers: 0
    settle_time: 0.5                         # [s (wall)] extra wait after the graph is complete (endpoint matching)
    publish_ground_truth: true               # [-] also publish the noise-free state on /awoisv/ground_truth
    frame_id: odom                           # [-] frame of /odom
    child_frame_id: base_link                # [-] body frame of /odom
    speed_kp: 4.0                            # [1/s] speed loop proportional gain
    speed_ki: 4.0                            # [1/s^2] speed loop integral gain
    stats_file: ""                           # [-] write timing and ECU counters (JSON) here at shutdown ('' = off)
    diagnostics_period: 0.5                  # [s] period of the /diagnostics status
recorder:
  ros__parameters:
    bag_path: ""                             # [-] new bag directory ('' = ./awoisv_<date>_<time>)
    # [-] topics to record (must be in the project topic table)
    topics: [/odom, /awoisv/ground_truth, /awoisv/wheel_state, /clock, /awoisv/reference_path,
             /awoisv/reference_horizon, /awoisv/steer_cmd, /awoisv/speed_cmd, /awoisv/mpc_status,
             /awoisv/wheel_cmd, /awoisv/path_input, /diagnostics]
    # [-] key=value pairs stored in the bag's metadata.yaml custom_data (the HIL runner adds the scenario)
    metadata: [recorded_by=awoisv_ros recorder]
    storage: mcap                            # [-] rosbag2 storage: mcap | sqlite3
    diagnostics_period: 1.0                  # [s] period of the /diagnostics status
    match_check_period: 0.1                  # [s] period of the check which topics have matched a publisher (a change is reported on /diagnostics at once)
    # [s] MCAP: messages are handed to the kernel at least this often (bag time and steady time); a killed recorder loses at most this much
    flush_period: 0.5
