# The paper's rotating disk: the LED on the rim of a disk whose path is ~610 px across in the
# image, tangential image speed speed_px_s (Table "Decoding accuracy with GA-UKF at different
# speeds and frequencies"). disk_sweep.yaml runs 1500..10000 px/s x 1/5/10 kHz.
schema: 1
name: disk
description: LED on a rotating disk, 610 px path diameter, 3000 px/s, 5 kbit/s, indoor.
duration_us: 300000
seed: 11
camera:
  f_number: 4
  focus_distance_m: 1.0
transmitters:
  - name: disk_led
    led: normal
    bit_rate_hz: 5000
    rise_time_us: 2
    fall_time_us: 2
    message_file: ../messages/earendel.txt
    repeats: 0
    # The disk's LED blinks its text from the first instant, as on the paper's rig, where the
    # camera starts recording a transmission already running: acquisition needs blinking, so
    # with an idle lead-in (default 20 bits, 20 ms at 1 kbit/s) the 20 ms acquisition allowance
    # (docs/metrics.md) would be spent on a steady LED no receiver can find.
    lead_in_us: 0
    motion:
      type: circular
      centre_px: [640, 360]
      diameter_px: 610
      speed_px_s: 3000
      range_m: 1.0
      direction: cw
background:
  illuminance_lux: 400
