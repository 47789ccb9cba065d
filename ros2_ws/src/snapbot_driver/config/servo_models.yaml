# Dynamixel servo models as data: the registers the driver uses, from the
# ROBOTIS e-Manual control tables (emanual.robotis.com/docs/en/dxl/x/xl320,
# .../x/xm430-w210), cross-checked against ROBOTIS' dynamixel-workbench
# (dynamixel_item.cpp). Addresses in bytes, sizes in bytes, little-endian.
#
# Position scale: goal and present positions run 0..max_tick; range_ticks
# ticks span range_deg degrees (XL-320: 1023 ticks over 300 deg; XM430: 4096
# ticks a turn). `center` is the tick of the servo's middle, the joint's zero
# before calibration.
#
# hardware_error_bits: names of the Hardware Error Status bits where they are
# cross-checked; other bits are reported as numbers.
#
# sync_read: whether the model answers Protocol 2.0 SYNC_READ (0x82). When
# false the bus falls back to one READ per servo.
#
# Health (snapbot_driver.health): present_temperature in C, present_voltage
# in 0.1 V, present_load in 0.1 % of the stall torque; load_encoding says how
# its sign is stored: direction_bit (XL-320: 0-1023 one way, 1024-2047 the
# other, bit 10 = clockwise) or signed (X-series: a signed 16-bit value).
models:
  xl320:
    description: ROBOTIS XL-320 (the paper's Snapbot servo)
    model_number: 350
    rated_voltage: 7.4    # V: the stall torque and speed of the datasheet are at this supply
    protocol: 2.0
    max_tick: 1023
    range_ticks: 1023
    range_deg: 300.0      # 0.293 deg a tick
    center: 512
    sync_read: true
    registers:            # name: [address, size]
      model_number:          [0, 2]
      id:                    [3, 1]
      torque_enable:         [24, 1]
      goal_position:         [30, 2]
      moving_speed:          [32, 2]
      present_position:      [37, 2]
      present_speed:         [39, 2]
      present_load:          [41, 2]
      present_voltage:       [45, 1]
      present_temperature:   [46, 1]
      moving:                [49, 1]
      hardware_error_status: [50, 1]
    load_encoding: direction_bit
  xm430_w210:
    description: ROBOTIS XM430-W210-T/R (Snapbot V2)
    model_number: 1030
    rated_voltage: 12.0
    protocol: 2.0
    max_tick: 4095        # position control mode (one turn)
    range_ticks: 4096
    range_deg: 360.0      # 0.088 deg a tick
    center: 2048
    sync_read: true
    registers:
      model_number:          [0, 2]
      id:                    [7, 1]
      torque_enable:         [64, 1]
      hardware_error_status: [70, 1]
      profile_velocity:      [112, 4]
      goal_position:         [116, 4]
      moving:                [122, 1]
      moving_status:         [123, 1]
      present_load:          [126, 2]
      present_velocity:      [128, 4]
      present_position:      [132, 4]
      present_voltage:       [144, 2]   # Present Input Voltage
      present_temperature:   [146, 1]
    load_encoding: signed
    hardware_error_bits:  # Hardware Error Status (70), X-series e-Manual
      0: input voltage
      2: overheating
      3: motor encoder
      4: electrical shock
      5: overload
