# One-relation test scene for the oracle's pour primitive (tests/test_stage_execute.py).
name: relation-pour
split: seen
seed: 3
objects:
  - category: cup
    pose: {x: 0.33, y: -0.14, yaw_deg: 0}
    contents: {beads: 20}
  - category: bowl
    pose: {x: 0.42, y: 0.10, yaw_deg: 0}
task: {relation: pour, subject: 0, object: 1}
camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
