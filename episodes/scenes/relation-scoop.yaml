# One-relation test scene for the oracle's scoop primitive (tests/test_stage_execute.py).
name: relation-scoop
split: seen
seed: 3
objects:
  - category: spoon
    pose: {x: 0.32, y: -0.15, yaw_deg: 0}
  - category: bowl
    pose: {x: 0.42, y: 0.10, yaw_deg: 0}
    contents: {beads: 507}
task: {relation: scoop, subject: 0, object: 1}
camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
