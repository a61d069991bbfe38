"""Stage 8, *outcome*: each relation's success predicate, measured and then decided."""
