# Snapbot's eight joints: the one place for their names, order and limits.
# Every package (driver, sim, learner) reads this file through
# snapbot_description.load_joint_table(); trajectories and /joint_states use
# this order. SI units: rad, rad/s, N m.
#
# Two joints a leg: `hip` turns about the leg frame's y axis (about +-43 deg),
# `knee` about its x axis (about +-40 deg). Legs: fl front-left, fr
# front-right, rl rear-left, rr rear-right (x forward, y left, REP 103).
# Velocity and effort: XL-320 at 7.4 V, 114 rpm no load, 0.39 N m stall.
joints:
  - {name: fl_hip,  lower: -0.7505, upper: 0.7505, velocity: 11.94, effort: 0.39}
  - {name: fl_knee, lower: -0.6981, upper: 0.6981, velocity: 11.94, effort: 0.39}
  - {name: fr_hip,  lower: -0.7505, upper: 0.7505, velocity: 11.94, effort: 0.39}
  - {name: fr_knee, lower: -0.6981, upper: 0.6981, velocity: 11.94, effort: 0.39}
  - {name: rl_hip,  lower: -0.7505, upper: 0.7505, velocity: 11.94, effort: 0.39}
  - {name: rl_knee, lower: -0.6981, upper: 0.6981, velocity: 11.94, effort: 0.39}
  - {name: rr_hip,  lower: -0.7505, upper: 0.7505, velocity: 11.94, effort: 0.39}
  - {name: rr_knee, lower: -0.6981, upper: 0.6981, velocity: 11.94, effort: 0.39}

# Position resolution of Snapbot's servos as the paper counts it: the XL-320,
# 0..1024 over 300 degrees. The sim quantises goals to it and the reward's
# tracking term counts tracking errors in it, whatever servo is fitted; the
# driver encodes goals with each model's own register scale
# (snapbot_driver/config/servo_models.yaml: the XL-320's 1023 ticks over 300 deg).
servo_resolution: {ticks: 1024, range_deg: 300.0}

# All joints at zero: legs straight out, the pose the robot stands in and the
# start of every episode.
home: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]

# The robot's left-right mirror image, for learning from the mirror image of
# every episode (dlpg.yaml `mirror`): each joint's counterpart on the other
# side and the sign that maps its angle. Hips press down on both sides (+1);
# a knee swings its foot counter-clockwise round the torso, which the mirror
# makes clockwise (-1).
mirror:
  fl_hip: [fr_hip, 1]
  fl_knee: [fr_knee, -1]
  fr_hip: [fl_hip, 1]
  fr_knee: [fl_knee, -1]
  rl_hip: [rr_hip, 1]
  rl_knee: [rr_knee, -1]
  rr_hip: [rl_hip, 1]
  rr_knee: [rl_knee, -1]

# The longest goal the trajectory contract accepts, repeats included (the
# driver and the sim refuse a longer one before anything moves): an episode's
# goal is about 7 s, a deploy gait 6 s. Without a bound a goal with two points
# 1e5 s apart tied the sim up for 1e7 s.
max_trajectory_duration: 60.0   # s
