# Ego-motion (the paper's Jetson test, supplementary video): the camera pans and drifts while a
# static LED blinks in front of a textured wall; the LED and the wall both move in the image.
schema: 1
name: ego_motion
description: Camera panning at 15 deg/s and drifting 0.2 m/s past a static LED at 3 m, wall at 6 m.
duration_us: 200000
seed: 71
camera:
  f_number: 4
  focus_distance_m: 3
  ego_motion:
    rotation_rate_deg_s: [0, 15, 2]
    velocity_m_s: [0.2, 0, 0]
transmitters:
  - name: beacon
    led: normal
    bit_rate_hz: 5000
    message_file: ../messages/earendel.txt
    repeats: 0
    motion: {type: static, position_px: [700, 360], range_m: 3}
background:
  illuminance_lux: 500
  texture:
    file: ../textures/brick_wall.png
    distance_m: 6
    width_m: 12
render:
  max_aperture_samples: 16
