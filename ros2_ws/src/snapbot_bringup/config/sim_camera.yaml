# The graph on the sim with the rendered ceiling camera and the localizer in
# the loop, as on the robot, every node on the sim's /clock
# (scripts/start_graph.sh sim; train_sim.sh --camera).
/**/sim:
  ros__parameters:
    use_sim_time: true
    real_time_factor: 0.0     # as fast as it can: its frames wait for the localizer
    camera_ack_topic: snapbot_localizer/frame   # the frame gate (snapbot_sim.frame_gate)
/**/localizer:
  ros__parameters:
    use_sim_time: true
/**/reward:
  ros__parameters:
    use_sim_time: true
    reset: sim
