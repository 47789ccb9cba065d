# sim.yaml without sim time (scripts/start_graph.sh sim --ground-truth
# --wall-clock): every stamp on the wall clock, the sim as fast as it can.
/**/sim:
  ros__parameters:
    real_time_factor: 0.0
    camera_rate: 0.0
/**/reward:
  ros__parameters:
    reset: sim
    pose_topic: snapbot_sim/ground_truth_pose
