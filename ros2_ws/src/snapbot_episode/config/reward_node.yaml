# reward_node parameters (snapbot_episode.settings.RewardSettings). SI units: m, s, rad.
# Defaults run the simulation with the localizer in the loop. Checked at
# start-up and at every change; the topics, the action and the reset service
# are read-only while the node runs, the rest applies from the next episode.
/**:
  ros__parameters:
    # Names are relative: a reward node started in a namespace (a rollout
    # worker, `-r __ns:=/w1`) talks to the sim or robot of that namespace.
    pose_topic: snapbot/pose            # or snapbot_sim/ground_truth_pose
    # Where the torso's tilt from the vertical comes from: a sensor_msgs/Imu of
    # the torso (its orientation; stamped, so each tilt falls in its episode):
    # the sim's physics, an IMU on the robot, or the localizer's estimate from
    # the markers (snapbot_localizer/tilt, the robot's graphs). '' = none:
    # falls are then judged from markers lost mid-view.
    tilt_topic: snapbot_sim/imu
    action: snapbot/execute_trajectory   # ExecuteTrajectory action of the driver or the sim
    # Between episodes: 'sim' calls reset_service; 'workspace' waits until the
    # robot is seen at rest inside `workspace` (the operator carries it back);
    # 'none' starts where the last episode ended.
    reset: sim
    reset_service: snapbot_sim/reset    # std_srvs/Trigger that 'sim' calls
    # xmin, xmax, ymin, ymax of the floor frame, m. The sim's operator
    # (snapbot_sim config/sim.yaml, operator_area) puts the robot back inside it.
    workspace: [-0.4, 0.4, -0.3, 0.3]
    # s to wait for a reset; workspace: once the operator is called the reset
    # waits for them without a limit (a call is answered, not timed out).
    reset_timeout: 120.0
    # workspace: s of ROS time the robot may stand where no episode can start
    # (out of view, outside the workspace, leaning) before the person at it is
    # called on snapbot/operator (OperatorCall; docs/graph.md, the operator).
    operator_after: 1.0
    default_profile: curriculum_1       # used when a request names none
    lead_in_time: 0.5                   # s, at least, to move to the first point
    # s holding the first point after the lead-in; the episode (and its start
    # pose) begins then. The lead-in, this hold and the episode are one goal, so
    # that nothing between them depends on how fast replies travel
    # (docs/speed.md, reproducibility). 0.084 = the lead-in's last command
    # interval (0.05 s) and one pose period (17 physics steps): the gap the
    # in-process runs had when these were separate goals, so they are unchanged.
    lead_in_hold: 0.084
    settle_time: 0.3                    # s after the motion before the end pose
    pose_timeout: 5.0                   # s to wait for a fresh pose
    min_poses: 5                        # fewer poses in an episode: invalid
    max_pose_gap: 1.0                   # s without a pose: markers lost
    # Outcomes (docs/graph.md): tilting past fall_tilt is a fall; markers lost
    # within view_margin of the edge of `view` (the floor the camera sees, at
    # marker height) mean the robot walked out (scored on the poses seen); lost
    # elsewhere mid-view is a fall without a tilt source and invalid with one
    # that says upright.
    fall_tilt: 1.0472                   # rad (60 deg)
    # The tilt guard: the torso tipping past guard_tilt while a trajectory
    # plays cancels it, the servos hold where they are, and the episode is a
    # fall for learning, "caught" in its message (docs/graph.md, the tilt
    # guard). Walking gaits stay under about 25 deg; pi turns the guard off.
    guard_tilt: 0.6109                  # rad (35 deg)
    # A robot standing is within a few degrees of upright. Leaning further at
    # rest no episode starts from it: the reset (workspace) moves its legs home
    # first, and if it still leans calls the operator; a gait from where it
    # stands is refused.
    start_tilt: 0.2618                  # rad (15 deg)
    # xmin, xmax, ymin, ymax of the floor frame, m; [] = what the sim's ceiling
    # camera sees at the localizer's marker_height (its calibration,
    # snapbot_localizer config/calibration_sim.yaml: about 1.48 m x 1.10 m).
    # On the robot: the real camera's.
    view: []
    view_margin: 0.08                   # m
    action_timeout_margin: 30.0         # s on top of the trajectory's duration
