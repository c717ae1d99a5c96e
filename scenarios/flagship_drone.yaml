# The flagship run (the README's first command): an LED on a drone flying an agile random 3-D
# trajectory 7–9 m from the camera (speed bound 20 m/s, accelerations up to 60 m/s²; with these
# settings the image speed averages ≈ 1500 px/s and peaks at ≈ 2600 px/s, and the drone stays in
# view), sending a paragraph of text at 5 kbit/s, outdoors in daylight. The LED idles (steadily
# on) for 22 ms, then sends the paragraph once (1.37 s); the receiver must find the transmitter
# with no prior — it can only do so once the LED blinks — track it and decode every word.
schema: 1
name: flagship_drone
description: Drone-borne bright LED at 7-9 m, up to 2600 px/s, 5 kbit/s UART 7E2, a paragraph of text, daylight.
duration_us: 1420000
seed: 2026
camera:
  f_number: 2.8
  focus_distance_m: 8
transmitters:
  - name: drone_led
    led: bright
    bit_rate_hz: 5000
    message_file: messages/earendel.txt
    repeats: 1
    lead_in_us: 22000
    motion:
      type: drone
      centre_px: [640, 360]
      range_m: 8
      extent_m: [1.5, 0.8, 1.5]
      max_speed_m_s: 20
      max_accel_m_s2: 60
      turn_time_s: 0.25
background:
  illuminance_lux: 0
  daylight_lux: 15000
