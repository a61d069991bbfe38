# Success thresholds of the six relations (DESIGN §7). Every episode records the raw
# measurements, so `mrg-score --criteria OTHER.yaml` can re-decide success offline.
scoop:
  min_beads_on_head: 1          # beads resting on the subject's head after the 1 s hold
  max_object_lift_m: 0.02       # the target's base never rose more than 2 cm (not lifted by the tool)
pour:
  min_fraction_in_target: 0.5   # of the subject's beads, inside the object's interior
cut:
  max_blade_depth_fraction: 0.2 # lowest blade edge inside the footprint, as a fraction of the object's height
  max_object_motion_m: 0.05     # the object must not be pushed away
contain:
  min_centre_inside: 1          # 1 = the object's centre is inside the subject's interior
  max_final_speed_mps: 0.02     # ... and at rest
wipe:
  min_fraction_removed: 0.5     # of the crumbs on the object's surface, pushed off it
dump:
  min_fraction_in_target: 0.5   # of the subject's contents, inside the object's interior
