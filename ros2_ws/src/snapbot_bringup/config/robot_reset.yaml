# Over a sim graph (train_sim.sh --robot-reset, start_graph.sh --params): the
# robot's reset on the sim. The reward node waits for the robot at rest in
# its workspace instead of resetting the sim; the sim carries back only what
# the person at the robot would (a fall, a robot outside the workspace, once
# at rest: docs/sim.md, the operator); the learner walks the robot back
# between episodes (docs/graph.md, walk-back). For measuring what training
# on the robot will ask of its operator, in sim time.
/**/sim:
  ros__parameters:
    operator: true
    # The floor's friction by place, squares of 0.3 m (a robot on one floor
    # walks across its seams, dust and wear), not a draw at each carry-back.
    friction_patch: 0.3
/**/reward:
  ros__parameters:
    reset: workspace
/**/learner:
  ros__parameters:
    walk_back: true
