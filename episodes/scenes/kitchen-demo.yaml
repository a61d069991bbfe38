# The default scene of `mrg-run`: a spoon, a bowl of beads, a cup, a knife and an apple.
# Task: scoop the bowl's beads with the spoon. `mrg-run --dry-run` lists the GT MRG.
name: kitchen-demo
split: seen
seed: 7
objects:
  - category: spoon
  - category: bowl
    contents: {beads: 459}
  - category: cup
  - category: knife
  - category: apple
task: {relation: scoop, subject: 0, object: 1}
camera: {jitter_m: 0.0, jitter_deg: 0.0, depth_noise: false}
