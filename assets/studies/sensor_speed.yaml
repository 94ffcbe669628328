# The sensor-speed experiment the paper could not run: does a faster camera keep a pushed object
# in the hand? The lift scenario grasps the object on the table, lifts it 10 cm and holds it; at
# 3.5 s a horizontal impulse hits it. Each run is one camera (frame rate x latency), one push, one
# object and one seed; success is the lift's criteria (lifted, never back on the table, ends
# within 1 cm of where it sat in the hand).
#   graspd study run assets/studies/sensor_speed.yaml --jobs 2      (resumable: rerun to finish)
#   graspd study report study-results/sensor_speed
name: sensor_speed
description: lift with a push; vision rate x latency x push magnitude x object x seed
scenario: lift
physics: ode
duration_s: 6
timeout_s: 600
objects: [sphere, box, cylinder, bottle]
seeds: {from: 1, to: 10}
grid:
  vision.rate_hz: [1000, 500, 250, 120, 60, 30]
  vision.latency_ms: [1, 5, 10, 20, 33, 66]
  # From always held to always lost. Pilot runs (seed 1, 1 kHz / 1 ms camera) held the sphere at
  # 0.1 N s and lost it at 0.15; cylinder and bottle held at 0.12, lost at 0.3; the box held at
  # 0.4, lost at 0.8. assets/studies/sensor_speed_pilot.yaml is a 108-run cut of this grid.
  scenario.push_impulse_Ns: [0.05, 0.1, 0.15, 0.2, 0.3, 0.5, 0.8]
figures:
  heatmap: {x: vision.rate_hz, y: vision.latency_ms, rows: object, columns: scenario.push_impulse_Ns}
  distributions: [grasp.pushes.0.estimate_recovery_s, grasp.pushes.0.estimate_error_peak_m, grasp.pushes.0.drift_peak_m]
  traces: {seeds: [1], max: 8}
