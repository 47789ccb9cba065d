# localizer_node parameters (snapbot_localizer). SI units: m, s, rad.
# Defaults run the simulation; on the robot set calibration_file (written by
# `calibrate`), camera_device and re-check the robot facts below.
/**:
  ros__parameters:
    # --- sources --------------------------------------------------------
    calibration_file: ''      # '' = share/snapbot_localizer/config/calibration_sim.yaml
    camera_device: ''         # '' = subscribe /camera/image_raw; '0' = /dev/video0; or a path/URL
    camera_rate: 30.0         # Hz, polling a camera_device
    publish_debug_image: false  # /snapbot_localizer/debug_image, circles and pose drawn
    image_reliability: reliable # or best_effort, for a camera driver that only offers that

    # --- detector (OpenCV HSV: H 0..179, S and V 0..255) ---------------
    # Hue and saturation carry the colour; the low V floor keeps markers in a
    # dimmer room. Sim renders: yellow H 27, blue H 112, both S 255; the grey
    # floor and torso have S < 20.
    yellow_hsv_low: [18, 90, 50]
    yellow_hsv_high: [38, 255, 255]   # H, S, V upper bounds of the yellow marker
    blue_hsv_low: [100, 90, 40]       # H, S, V lower bounds of the blue marker
    blue_hsv_high: [130, 255, 255]    # H, S, V upper bounds of the blue marker
    min_radius_px: 3.0        # sim default camera: markers are 11 px in radius
    max_radius_px: 40.0       # px, larger circles are not markers
    hough_vote_share: 0.2     # Hough accumulator threshold / blob circumference
    min_fill: 0.6             # share of the found circle the colour must fill
    open_kernel: 3            # px, removes noise speckles from the masks

    # --- robot facts ----------------------------------------------------
    # The discs' size and places on the torso are snapbot_description's
    # (mjcf/snapbot.xml, read by snapbot_description.markers): 0.07 m apart,
    # midpoint the torso centre. Their top faces stand 0.1364 m above the
    # floor in the home pose (the sim's physics, SnapbotSim marker_positions_3d;
    # measure it on the robot); an error of 1 cm here moves a pose at the edge
    # of the view by about 7 mm (parallax).
    marker_height: 0.1364
    center_offset: [0.0, 0.0]   # body frame, from the markers' midpoint to the robot's origin

    # --- plausibility: no pose rather than a wrong one ------------------
    marker_distance_tolerance: 0.012   # m on the floor
    max_speed: 0.5            # m/s; Snapbot walks well under 0.2 m/s
    max_yaw_rate: 6.0         # rad/s
    jump_margin: 0.02         # m, allowed on top of max_speed * dt
    yaw_margin: 0.15          # rad, allowed on top of max_yaw_rate * dt
    reacquire_frames: 3       # consistent frames that confirm a teleport (sim reset)
