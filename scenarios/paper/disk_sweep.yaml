# Disk speed x bit rate, as in the paper's speed table. Each bit-rate case also sets a duration
# long enough for ~100 characters (11 bits each) plus the lead-in.
schema: 1
sweep: disk_speed_vs_bit_rate
base: disk.yaml
axes:
  - key: motion.speed_px_s
    values: [1500, 3000, 4500, 6000, 10000]
  - name: bit_rate
    cases:
      - {name: 1khz, set: {bit_rate_hz: 1000, duration_us: 1200000}}
      - {name: 5khz, set: {bit_rate_hz: 5000, duration_us: 250000}}
      - {name: 10khz, set: {bit_rate_hz: 10000, duration_us: 125000}}
  - key: seed
    values: [11, 12, 13]
