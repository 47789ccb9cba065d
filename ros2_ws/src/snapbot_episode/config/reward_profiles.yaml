# Snapbot's reward profiles: Table I of the paper (section IV-B).
#   reward = r_fwd + r_rot + r_mov + r_track
#   r_fwd   = alpha[context] * (d_fwd - d_offset)           d_fwd in mm, along the start heading
#   r_rot   = beta[context] * dtheta   (|dtheta| for go_straight)   dtheta in degrees, CCW positive
#   r_mov   = mov_gain * d_total                             d_total in mm, path length
#   r_track = track_gain * max(0, dq - track_threshold)      dq in ticks of the paper's servo
# The paper's units are used here only; every ROS interface is in SI units.
contexts: [turn_left, go_straight, turn_right]
# Each context's left-right mirror image: a turn left seen in a mirror is a
# turn right and earns what it earned (beta_R = -beta_L, alpha_R = alpha_L in
# every profile); going straight stays going straight (|dtheta|).
mirror_contexts: {turn_left: turn_right, go_straight: go_straight, turn_right: turn_left}
# What counts as a learned gait (the paper's Fig. 7 skills) over its 3 cycles
# (6 s), and no fall: the evaluator's verdict on the policy
# (snapbot_evaluation), and the learner's on its own recent episodes before
# it walks the robot back with them (docs/graph.md, walk-back). SI: m, rad.
criteria:
  go_straight: {min_d_fwd: 0.30, max_abs_heading: 0.2618}   # >= 300 mm, within 15 deg
  turn_left: {min_heading: 1.5708}                          # >= +90 deg
  turn_right: {max_heading: -1.5708}                        # <= -90 deg

# dq: tracking errors arrive in rad and are counted in ticks of the paper's
# servo, snapbot_description's servo_resolution (config/joints.yaml).
mov_gain: 0.01
track_gain: -10.0
track_threshold: 100.0

# Falls (an extension of Table I, which the paper did not need on a robot
# that an operator caught): an episode in which the robot tipped past the
# reward node's fall_tilt, or lost its markers mid-view, scores `fall_reward`
# instead of its terms. It is a fixed value below what upright episodes
# earn in practice (about a 200 mm walk backwards, or a 100 degree turn the
# wrong way), so the learner learns away from falls; the update weights
# depend on reward ranks within a context, so its size distorts nothing else.
profiles:
  scratch:
    alpha: {turn_left: 0.05, go_straight: 1.0, turn_right: 0.05}
    d_offset: 0.0
    beta: {turn_left: 10.0, go_straight: -1.0, turn_right: -10.0}
    fall_reward: -1000.0
  curriculum_1:
    alpha: {turn_left: 1.0, go_straight: 10.0, turn_right: 1.0}
    d_offset: 0.0
    beta: {turn_left: 2.0, go_straight: -1.0, turn_right: -2.0}
    fall_reward: -2000.0
  curriculum_2:
    alpha: {turn_left: 0.1, go_straight: 2.0, turn_right: 0.1}
    d_offset: 0.0
    # Table I prints beta_R = +10 here, which would pay the turn-right context
    # for turning left (CCW); every other row has beta_R = -beta_L. Shipped: -10.
    beta: {turn_left: 10.0, go_straight: -1.0, turn_right: -10.0}
    fall_reward: -1000.0
