# Servo calibration of one Snapbot, per joint of snapbot_description's joint
# table (all eight, any order here; ids 1..8 in joint-table order by default).
#
#   id         Dynamixel id on the bus (1..252, unique)
#   offset     rad: servo angle from the model's center tick when the joint is
#              at 0 rad (how far the horn was mounted off centre)
#   direction  +1 or -1: whether joint-positive turns the servo tick-positive
#   lower/upper  rad, joint frame: the calibrated safe range of this joint on
#              this robot (mechanical stops, cables). Goals outside it are
#              refused even if the joint table allows them; it must map inside
#              the servo's tick range.
#
# servo angle (rad) = direction * q + offset;  tick = center + angle / rad_per_tick
joints:
  fl_hip:  {id: 1, offset: 0.0, direction: 1, lower: -0.7505, upper: 0.7505}
  fl_knee: {id: 2, offset: 0.0, direction: 1, lower: -0.6981, upper: 0.6981}
  fr_hip:  {id: 3, offset: 0.0, direction: 1, lower: -0.7505, upper: 0.7505}
  fr_knee: {id: 4, offset: 0.0, direction: 1, lower: -0.6981, upper: 0.6981}
  rl_hip:  {id: 5, offset: 0.0, direction: 1, lower: -0.7505, upper: 0.7505}
  rl_knee: {id: 6, offset: 0.0, direction: 1, lower: -0.6981, upper: 0.6981}
  rr_hip:  {id: 7, offset: 0.0, direction: 1, lower: -0.7505, upper: 0.7505}
  rr_knee: {id: 8, offset: 0.0, direction: 1, lower: -0.6981, upper: 0.6981}
