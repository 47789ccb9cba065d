# The sim made cheaper for training through the graph (scripts/train_sim.sh
# --fast loads this over training.yaml): what bounds the graph's rate is the
# sim's serial work an episode, its physics and the Python and publishing
# around each message (docs/speed.md, what bounds the rate).
# - timestep 4 ms instead of 2: half the physics steps. The servo model
#   keeps its speeds (the rate limit is per second), and MuJoCo's default
#   contact time constant (solref, 20 ms) stays above twice the step.
# - pose_rate 10 Hz instead of 30: the ground-truth pose and the IMU at the
#   sim camera's rate (camera_rate), at which the localizer gives the reward
#   node its poses on the camera path. A third of those messages.
# Every result differs from the default sim's (the same seed learns other
# gaits), so runs trained with it are compared only with each other; the
# evaluator (scripts/run_node.sh snapbot_evaluation evaluate) still plays every policy on the default
# 2 ms physics.
/**:
  ros__parameters:
    timestep: 0.004
    pose_rate: 10.0
