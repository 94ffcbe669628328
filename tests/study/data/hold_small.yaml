# A quick study for the tests: the hold scenario without physics (a fraction of a second per run).
name: hold_small
description: test study (hold, no physics)
scenario: hold
physics: none
duration_s: 0.3
timeout_s: 60
objects: [sphere]
seeds: [1, 2]
grid:
  vision.rate_hz: [1000, 30]
  vision.latency_ms: [1, 33]
figures:
  heatmap: {x: vision.rate_hz, y: vision.latency_ms, rows: object}
  distributions: [convergence.initial_s]
  traces: {seeds: [1], max: 4}
