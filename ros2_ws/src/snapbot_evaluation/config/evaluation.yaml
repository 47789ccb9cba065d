# What counts as a learned gait (the paper's Fig. 7 skills), checked
# by snapbot_evaluation.evaluate over several trials of the policy's trajectory
# (z = 0, no exploration), each in a perturbed sim. SI units: m, rad.
criteria:
  go_straight: {min_d_fwd: 0.30, max_abs_heading: 0.2618}   # >= 300 mm, within 15 deg
  turn_left: {min_heading: 1.5708}                          # >= +90 deg
  turn_right: {max_heading: -1.5708}                        # <= -90 deg
# Every context: no trial may fall (the reward node's fall_tilt).
trials: 5
# Trial 0 is the nominal sim; the others draw, uniformly, a scale of every
# geom's sliding friction and of every body's mass, and reset noise (rad, on
# the joints and the start heading).
friction_scale: [0.8, 1.2]
mass_scale: [0.8, 1.2]
reset_noise: 0.03
