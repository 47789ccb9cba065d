# Defaults of the Snapbot simulation: the fields of snapbot_sim.settings.SimConfig,
# which are SnapbotSim's settings and sim_node's parameters (same names;
# `--ros-args -p name:=value` or `--params-file` override them).
# SI units, angles of the camera in degrees (MuJoCo's fovy).
/**:
  ros__parameters:
    # Ceiling camera: straight down from camera_height; with 55 deg vertical field
    # of view a 640x480 image covers about 1.67 m x 1.25 m of floor.
    camera_height: 1.2      # m
    camera_fovy: 55.0       # deg, vertical
    camera_x: 0.0           # m, world position above the floor
    camera_y: 0.0           # m
    image_width: 640        # px
    image_height: 480       # px
    render_samples: 0       # MSAA samples; 4 smooths edges, ~2x render time on a CPU

    # Physics and servos
    timestep: 0.002         # s
    quantize: true          # goals in ticks of a 0..1024 servo over 300 deg
    rate_limit: true        # goals move at most at the joint table's velocity
    # Pacing of the physics to the wall clock: 1 = real time, r = r times real
    # time at most (slower when the CPU cannot keep up), 0 = as fast as possible.
    # With use_sim_time (the sim publishes /clock, physics runs between goals)
    # 0 makes every millisecond of wall-clock latency in the graph that much more
    # sim time: set a factor (scripts/start_graph.sh).
    real_time_factor: 0.0
    # Between goals under use_sim_time (the world goes on, servos holding): for
    # idle_fast_time s of sim time after a goal or a reset (what an episode
    # waits for then: the settle, the end pose, the joints after a reset) the
    # physics keeps real_time_factor, then it runs at idle_time_factor. Nobody
    # waits on that idle world, and everything it publishes at its rates in sim
    # time (pose, tilt, joints, /clock) costs every subscriber per message:
    # at 50x between goals that was most of the graph's CPU (docs/speed.md).
    # With servo_bus both factors must be 1 (the robot's world is real time).
    idle_time_factor: 1.0
    idle_fast_time: 1.0     # s of sim time
    settle_time: 0.5        # s of physics after a reset (then on until at rest, with rest_hold)
    # A robot at rest between goals is held exactly: once every joint, the
    # torso's turn and the torso have stayed slower than these for rest_time s
    # of sim time, the idle physics stops integrating (the clock goes on, poses,
    # joints and frames come from the held state) until a goal, a new servo
    # goal or a reset. A standing robot whose servos hold is at rest; what it
    # leaves out is micro-drift below these speeds. Why: how much sim time
    # passes between goals depends on the wall clock, and the drift over it
    # would make the state a goal starts from, and with it a run, depend on the
    # wall clock (docs/speed.md, reproducibility). A robot that slides, tips
    # or creeps faster goes on as physics says.
    rest_hold: true
    rest_time: 0.1          # s of sim time
    rest_joint_speed: 0.01  # rad/s
    rest_body_speed: 0.001  # m/s
    reset_noise: 0.0        # rad, uniform noise on joints and yaw at reset
    # Domain randomisation: at every reset, every geom's sliding friction and
    # every body's mass and inertia are scaled by U(lo, hi) (from the seed);
    # [a, a] is a fixed scale. [1, 1] is the nominal robot on the nominal floor.
    friction_scale: [1.0, 1.0]
    # m; > 0: the floor's friction varies by place instead of by reset: squares
    # of this size, each with its own scale from friction_scale (drawn from the
    # seed, fixed for the run), the one under the torso applying. For the
    # robot's reset (snapbot_bringup config/robot_reset.yaml), which resets only
    # at a carry-back: one draw a reset would tie the floor to how often the
    # operator came (docs/sim.md, domain randomisation). 0: one friction a reset.
    friction_patch: 0.0
    mass_scale: [1.0, 1.0]  # [lo, hi] of every body's mass and inertia scale (friction_scale: the floor's)
    marker_view_limit: 70.0 # deg: a marker face turned further from the camera is not seen
    # The robot as it differs from the model, fixed (config/variants.yaml: named
    # robots that are not the model, held out of training). 1 and 0: the model.
    servo_torque_scale: 1.0    # stall torque and P gain (the supply voltage, hot windings)
    servo_gain_scale: 1.0      # P gain alone (a softer servo)
    joint_friction_scale: 1.0  # joint friction loss (the gears)
    com_offset: [0.0, 0.0]     # m, x forward, y left: the torso's centre of mass moved
    seed: 0                 # of the reset noise and the randomised scales
    seed_offset: 0          # added to seed: rollout worker K draws from seed + K - 1
                            # (snapbot_bringup config/workers.yaml)

    # sim_node only
    camera_rate: 10.0       # Hz of /camera/image_raw (sim time while a trajectory runs); 0 disables
    joint_state_rate: 50.0  # Hz of /joint_states (wall clock; under use_sim_time: sim time, at most
                            # one each 2.5 ms of wall time); 0 disables
    pose_rate: 30.0         # Hz of /snapbot_sim/ground_truth_pose and /snapbot_sim/imu; 0 disables
    clock_rate: 100.0       # Hz of sim time at most: /clock under use_sim_time (and at most one each
                            # 2.5 ms of wall time), sent after a run of physics steps, not on a grid
    # Under use_sim_time, with a topic here (the localizer's snapbot_localizer/frame,
    # std_msgs/Header stamped like each image it processed), a camera frame waits
    # until all but camera_ahead of those sent have been processed (at most 0.5 s
    # of wall time for one never answered): the world then runs as fast as
    # rendering and localization allow and no frame is lost to a queue
    # (snapbot_sim.frame_gate). '' = frames never wait, as a real camera's.
    camera_ack_topic: ''
    camera_ahead: 3         # 2 gave 3.9x real time against 4.5x, twice each (CHANGELOG.md); the
                            # localizer's image queue holds 5

    # The robot's stack against the sim (scripts/start_graph.sh robot-sim)
    servo_bus: ''           # '' = the sim offers the action and /joint_states; a path = the
                            # eight servos as a Dynamixel bus on a pty linked at that path,
                            # for driver_node (its port); the sim then runs in real time
    servo_model: xl320      # the bus's control table: xl320 or xm430_w210 (snapbot_driver)
    servo_calibration_file: ''  # '' = snapbot_driver's config/calibration.yaml, what the driver reads
    operator: false         # carry a fallen robot, or one outside operator_area, back to the
                            # origin once it rests 1 s (the person at the robot)
    # m, xmin xmax ymin ymax: the reward node's workspace (snapbot_episode
    # config/reward_node.yaml; a test holds them equal), so that the operator
    # only picks up a robot the reward node will not start from
    operator_area: [-0.4, 0.4, -0.3, 0.3]
    # rad (15 deg): tilted further, the robot needs righting: the reward node's
    # start_tilt (a test holds them equal), past which it starts no episode
    operator_tilt: 0.2618
    # m, m, rad: where the robot stands when the node starts (a test of the
    # walk-back starts it near the edge); the reset service and the operator
    # put it at the origin.
    start_pose: [0.0, 0.0, 0.0]
