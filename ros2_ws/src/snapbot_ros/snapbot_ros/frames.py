"""The graph's frames, named once (REP 103): the world on the floor, of every
pose; the ceiling camera, of its images; the robot's torso, of its IMU."""

FLOOR_FRAME = 'floor'
CAMERA_FRAME = 'ceiling_camera'
TORSO_FRAME = 'torso'
