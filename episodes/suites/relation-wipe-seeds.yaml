# relation-wipe (episodes/scenes/relation-wipe.yaml) re-drawn with seeds 0-7: the same cloth and
# plate categories and poses, other dimensions, colours, frictions and crumb layout. For the
# oracle's wipe primitive across draws: python benchmarks/oracle_suite.py --suite THIS --jobs 2
name: relation-wipe-seeds
description: relation-wipe re-drawn with seeds 0-7 (oracle wipe survey)
scenes:
- name: relation-wipe-s0
  split: seen
  seed: 0
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s1
  split: seen
  seed: 1
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s2
  split: seen
  seed: 2
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s3
  split: seen
  seed: 3
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s4
  split: seen
  seed: 4
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s5
  split: seen
  seed: 5
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s6
  split: seen
  seed: 6
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
- name: relation-wipe-s7
  split: seen
  seed: 7
  objects:
  - category: cloth
    pose:
      x: 0.32
      y: -0.15
      yaw_deg: 0
  - category: plate
    pose:
      x: 0.42
      y: 0.1
      yaw_deg: 0
    contents:
      crumbs: 20
  task:
    relation: wipe
    subject: 0
    object: 1
  camera:
    jitter_m: 0.0
    jitter_deg: 0.0
    depth_noise: false
