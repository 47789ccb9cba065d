# Robots that are not the model: named sets of sim parameters (config/sim.yaml)
# that stand for a user's Snapbot as it may differ from the MJCF. Held out:
# training (config/training.yaml) draws the floor's friction from x0.8-1.2
# and trains on a 25 % heavier robot; no variant lies inside that, and none
# of these parameters is ever drawn. Used by
#   scripts/run_node.sh snapbot_evaluation evaluate RUN --variant NAME
#   scripts/train_sim.sh --variant NAME ...   (the sim is that robot)
# Why each value (XL-320 e-manual: 0.39 N m stall torque and 114 rpm at 7.4 V,
# 6-8.4 V operating range; copper's resistance +0.39 % per K):
variants:
  battery_low:
    why: a 2S LiPo sagging to 6.5 V under load (3.25 V a cell, near its cut-off); torque x 6.5/7.4
    servo_torque_scale: 0.88
  servos_weak:
    why: >-
      the battery at 6.0 V, the XL-320's minimum (x0.81), and windings 50 K hotter after an
      hour of walking (resistance x1.2, torque x0.83): about 30 % weaker
    servo_torque_scale: 0.68
  servos_soft:
    why: a servo whose position P gain is half the model's (the XL-320's P gain is a control-table setting)
    servo_gain_scale: 0.5
  gears_stiff:
    why: worn or dry gear trains, friction loss x5 (0.01 N m, 2.5 % of stall torque)
    joint_friction_scale: 5.0
  heavy:
    why: 35 % heavier than the model (a bigger battery, a camera mount); training's robot is 25 % heavier
    mass_scale: [1.35, 1.35]
  com_forward:
    why: the torso's centre of mass 20 mm forward (its 0.16 kg battery 50 mm off-centre, of 0.4 kg)
    com_offset: [0.02, 0.0]
  com_left:
    why: the torso's centre of mass 20 mm to the left (as com_forward, sideways)
    com_offset: [0.0, 0.02]
  floor_slippery:
    why: a polished floor or worn feet, half the model's sliding friction (training draws x0.8-1.2)
    friction_scale: [0.5, 0.5]
  floor_grippy:
    why: carpet or rubber feet, 1.6 times the model's sliding friction
    friction_scale: [1.6, 1.6]
