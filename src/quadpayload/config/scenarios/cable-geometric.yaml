# The field's baseline on the cable plant P2: cooperative geometric payload control (Lee,
# Sreenath, Kumar 2013; docs/baselines.md) with the known quad and payload drag fed forward,
# from a 5 s smooth start.
extends: cable-nsmc
name: cable-geometric
description: "cooperative geometric payload control (Lee, Sreenath, Kumar 2013) on the cable plant P2, 5 s smooth start"
reference:
  smooth_start: 5.0
controller:
  kind: geometric
