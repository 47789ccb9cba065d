# The sim as training uses it (scripts/train_sim.sh and train_inproc.py load
# this over sim.yaml unless --nominal).
# - The floor: every geom's sliding friction x U(0.8, 1.2), drawn at each reset.
# - The robot: 25 % heavier than the nominal one, in every episode. Gaits
#   learned on the nominal robot alone lean on the servos tracking them
#   closely: 20 % more mass (or servos 20 % weaker: a sagging battery) and their
#   tracking error grows from about 10 to 45-58 deg and they veer 30-50 deg.
#   Gaits learned on the heavier robot walk straight on every mass from x0.8 to
#   x1.2 (docs/gaits.md, torque margin). A fixed scale, not a range: a drawn
#   mass makes an episode's reward depend on the draw as much as on the
#   trajectory, and the ranking within a batch with it.
/**:
  ros__parameters:
    friction_scale: [0.8, 1.2]
    mass_scale: [1.25, 1.25]
