# The graph on the robot (scripts/start_graph.sh robot): driver_node on the
# servo bus of snapbot_driver config/driver.yaml, localizer_node on the
# ceiling camera, the reward node waiting for the operator between episodes.
# The floor calibration is the user's (start_graph.sh --calibration FILE).
/**/localizer:
  ros__parameters:
    camera_device: '0'        # /dev/video0 (start_graph.sh --camera-device DEV)
/**/reward:
  ros__parameters:
    reset: workspace          # the operator carries the robot back
    tilt_topic: snapbot_localizer/tilt   # no IMU: the markers' tilt (docs/localizer.md, tilt)
/**/learner:
  ros__parameters:
    walk_back: true           # between episodes the robot walks itself back into view (docs/graph.md)
