# driver_node parameters (snapbot_driver.player.DriverSettings): the node
# declares these with these defaults; pass another file with --params-file or
# override with -p. The bus, the calibration, state_rate and torque_on_start
# are read-only while it runs; the rest can change.
snapbot_driver:
  ros__parameters:
    port: /dev/ttyUSB0           # U2D2 / USB2Dynamixel
    baudrate: 1000000            # bit/s of the bus (the servos' own setting)
    servo_model: xl320           # a key of config/servo_models.yaml (xl320, xm430_w210)
    ids: []                      # []: the calibration file's; else 8 ids in joint-table order
    calibration_file: ''         # '': this package's config/calibration.yaml
    # The SDK's packet timeout is 2 x this + 2 ms. Keep it >= the USB adapter's
    # latency timer (FTDI default 16 ms; set /sys/bus/usb-serial/devices/ttyUSB0/latency_timer
    # to 1 and this to 1..4 for a faster bus and quicker fault detection).
    latency_timer_ms: 16.0
    state_rate: 25.0             # Hz, idle bus reads and /joint_states
    torque_on_start: true        # after the first good read, with goals = present positions
    torque_off_on_shutdown: true # else the servos hold their last goal
    torque_off_on_fault: true    # a servo fault or lost bus turns every servo's torque off
    max_read_failures: 10        # consecutive failed reads before FAULT
    approach_speed: 0.5          # rad/s, move to a trajectory's first point
    home_speed: 0.3              # rad/s, ~/go_home
