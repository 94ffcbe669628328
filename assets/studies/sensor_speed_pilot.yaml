# A 108-run cut of assets/studies/sensor_speed.yaml (3 cameras x 3 latencies x 3 pushes x 4 objects,
# seed 1): minutes on a laptop, to see where the transition lies before the full study.
name: sensor_speed_pilot
description: pilot of sensor_speed (seed 1)
scenario: lift
physics: ode
duration_s: 6
timeout_s: 600
objects: [sphere, box, cylinder, bottle]
seeds: [1]
grid:
  vision.rate_hz: [1000, 120, 30]
  vision.latency_ms: [1, 20, 66]
  scenario.push_impulse_Ns: [0.1, 0.3, 0.8]
figures:
  heatmap: {x: vision.rate_hz, y: vision.latency_ms, rows: object, columns: scenario.push_impulse_Ns}
  distributions: [grasp.pushes.0.estimate_recovery_s, grasp.pushes.0.estimate_error_peak_m]
  traces: {seeds: [1], max: 8}
