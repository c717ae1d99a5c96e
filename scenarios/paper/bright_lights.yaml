# Bright background lights: a steady lamp and mains lamps flickering at 100 Hz and 120 Hz near a
# slowly moving LED (the paper's failure mode (ii)).
schema: 1
name: bright_lights
description: LED moving at 800 px/s past a steady lamp and two flickering lamps, night, 5 kbit/s.
duration_us: 300000
seed: 51
camera:
  f_number: 2.8
  focus_distance_m: 6
transmitters:
  - name: led
    led: normal
    bit_rate_hz: 5000
    message_file: ../messages/earendel.txt
    repeats: 0
    motion:
      type: linear
      start_px: [400, 380]
      velocity_px_s: [800, 0]
      range_m: 6
background:
  illuminance_lux: 20
  distractors:
    - {position_px: [520, 300], range_m: 15, intensity_cd: 300, diameter_mm: 80}
    - {position_px: [700, 420], range_m: 10, intensity_cd: 150, diameter_mm: 60, flicker_hz: 100, flicker_depth: 0.8}
    - {position_px: [880, 340], range_m: 12, intensity_cd: 150, diameter_mm: 60, flicker_hz: 120, flicker_depth: 0.8, phase_deg: 30}
