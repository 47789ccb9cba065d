# The graph on the sim, episodes scored on the sim's ground-truth pose, every
# node on the sim's /clock: what scripts/train_sim.sh trains on
# (scripts/start_graph.sh sim --ground-truth). One --params-file for every
# node of the graph; each takes its own section, in any namespace (a rollout
# worker's too). Over each node's own config/ defaults.
/**/sim:
  ros__parameters:
    use_sim_time: true
    real_time_factor: 100.0   # the fastest with one sim on 2 cores (docs/speed.md)
    camera_rate: 0.0          # no camera: nothing looks at it
/**/reward:
  ros__parameters:
    use_sim_time: true
    reset: sim
    pose_topic: snapbot_sim/ground_truth_pose
