# driver_node parameters (snapbot_driver.player.DriverSettings): the node
# declares these with these defaults; pass another file with --params-file or
# override with -p. The bus, the calibration, state_rate, torque_on_start and
# health_rate are read-only while it runs; the rest can change.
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
    # s a command may fall behind its time. Behind by less, the latest due
    # command is written and the missed ones skipped (never a burst of them);
    # by more (the process stopped, the laptop suspended), the plan stops, the
    # servos hold, and the episode fails with the cause.
    max_lateness: 0.5
    # Servo health (snapbot_driver.health; /diagnostics): each servo's
    # temperature, input voltage and load, read between goals at health_rate
    # (never while a trajectory plays; 0 = not read). Limits for the XL-320 on
    # a 2S LiPo: it shuts itself down at 65 C (its Temperature Limit); 3.4 and
    # 3.2 V a cell under load are a battery to change soon and now. For the
    # XM430-W210 on 12 V: about 70 / 75 C and 11.1 / 10.5 V.
    health_rate: 1.0             # Hz
    temperature_warn: 55.0       # C
    temperature_error: 60.0      # C
    voltage_warn: 6.8            # V
    voltage_error: 6.4           # V
    load_warn: 0.9               # |load|, of the stall torque
