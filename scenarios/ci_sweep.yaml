# The CI sweep (tests/apps/sweep_ci_test.sh): 2 speeds x 2 bit rates of ci_moving.yaml, seconds
# in all; CI fails when a score falls below the floors given there.
schema: 1
sweep: ci
base: ci_moving.yaml
axes:
  - key: motion.speed_px_s
    values: [1000, 3000]
  - key: bit_rate_hz
    values: [5000, 10000]
