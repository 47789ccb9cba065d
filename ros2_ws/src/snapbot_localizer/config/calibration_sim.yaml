# Pixel -> floor calibration of the simulated ceiling camera (snapbot_sim
# SimConfig defaults: 1.2 m above the floor origin, fovy 55 deg, 640x480,
# image right = floor +x, image down = floor -y). Computed exactly from
# SnapbotSim.camera_model() (no distortion); the camera matrix lets the
# localizer re-aim the floor homography at the markers' height.
# tests/snapbot_localizer/test_sim_accuracy.py checks it against the sim.
homography:
- [0.0026028352527587314, 0.0, -0.8316058632564147]
- [-0.0, -0.0026028352527587314, 0.6233790430357161]
- [0.0, 0.0, 1.0]
plane_height: 0.0
camera_matrix:
- [461.03571047307986, 0.0, 319.5]
- [0.0, 461.03571047307986, 239.5]
- [0.0, 0.0, 1.0]
image_size: [640, 480]
source: snapbot_sim default ceiling camera (SimConfig defaults), from SnapbotSim.camera_model()
