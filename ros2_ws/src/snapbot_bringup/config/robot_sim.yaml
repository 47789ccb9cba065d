# The robot's graph against the sim (scripts/start_graph.sh robot-sim):
# driver_node on the sim's servos as a Dynamixel bus on a pty, the localizer
# on the sim's camera, the sim carrying the robot back like the operator.
# Real time, wall clock. The nodes run in the graph's log directory, where
# the pty's link is made.
/**/sim:
  ros__parameters:
    servo_bus: servo_bus      # the pty's link (the driver's port)
    operator: true
    real_time_factor: 1.0
/**/snapbot_driver:
  ros__parameters:
    port: servo_bus
/**/reward:
  ros__parameters:
    reset: workspace
    tilt_topic: snapbot_localizer/tilt
/**/learner:
  ros__parameters:
    walk_back: true
