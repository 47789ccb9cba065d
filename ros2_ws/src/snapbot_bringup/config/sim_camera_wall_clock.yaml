# sim_camera.yaml without sim time (scripts/start_graph.sh sim --wall-clock):
# the camera path in real time, the localizer judging speed by the images' stamps.
/**/sim:
  ros__parameters:
    real_time_factor: 1.0
/**/reward:
  ros__parameters:
    reset: sim
