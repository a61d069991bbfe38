# One-relation test scene for the oracle's dump primitive (tests/test_stage_execute.py).
name: relation-dump
split: seen
seed: 3
objects:
  - category: pan
    pose: {x: 0.36, y: -0.16, yaw_deg: 180}
    contents: {beads: 20}
  - category: bowl
    pose: {x: 0.42, y: 0.14, yaw_deg: 0}
task: {relation: dump, subject: 0, object: 1}
camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
