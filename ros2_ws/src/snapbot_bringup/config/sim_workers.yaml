# sim.yaml for several rollout workers (scripts/start_graph.sh sim
# --ground-truth --workers N): N sims share the cores, each paced at 50x
# (docs/speed.md). With workers.yaml, which gives each sim its own seed.
/**/sim:
  ros__parameters:
    use_sim_time: true
    real_time_factor: 50.0
    camera_rate: 0.0
/**/reward:
  ros__parameters:
    use_sim_time: true
    reset: sim
    pose_topic: snapbot_sim/ground_truth_pose
