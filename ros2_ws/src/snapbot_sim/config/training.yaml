# The sim as training uses it (scripts/train_sim.sh and train_inproc.py load
# this over sim.yaml unless --nominal).
# - The floor: every geom's sliding friction x U(0.8, 1.2), drawn at each reset.
# - The robot: 25 % heavier than the nominal one, in every episode. The gaits
#   learned on the nominal robot keep the servos at their torque limit about a
#   fifth of the time; 20 % more mass (or servos 20 % weaker: a sagging
#   battery) and they veer 30-50 deg or stall (docs/gaits.md). A gait that walks
#   the heavier robot keeps a torque margin on the nominal one. A fixed scale,
#   not a range: a drawn mass makes an episode's reward depend on the draw as
#   much as on the trajectory, and the ranking within a batch by it.
/**:
  ros__parameters:
    friction_scale: [0.8, 1.2]
    mass_scale: [1.25, 1.25]
