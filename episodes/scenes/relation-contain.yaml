# One-relation test scene for the oracle's contain primitive (tests/test_stage_execute.py).
name: relation-contain
split: seen
seed: 3
objects:
  - category: bowl
    pose: {x: 0.42, y: 0.10, yaw_deg: 0}
  - category: apple
    pose: {x: 0.33, y: -0.13, yaw_deg: 0}
task: {relation: contain, subject: 0, object: 1}
camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
