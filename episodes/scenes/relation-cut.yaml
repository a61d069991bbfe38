# One-relation test scene for the oracle's cut primitive (tests/test_stage_execute.py).
name: relation-cut
split: seen
seed: 3
objects:
  - category: knife
    pose: {x: 0.31, y: -0.15, yaw_deg: 0}
  - category: apple
    pose: {x: 0.42, y: 0.10, yaw_deg: 0}
task: {relation: cut, subject: 0, object: 1}
camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
