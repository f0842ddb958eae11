# A 1 kg box (0.6 x 0.6 x 0.1 m) under four quads, one cable at each corner of its top face, on
# the rigid plant (docs/model.md, Rigid payload): cooperative geometric control of the payload's
# position and attitude (Lee 2018), from a 5 s smooth start.
extends: cable-geometric
name: rigid-geometric
description: "geometric control of a rigid 1 kg box's position and attitude (Lee 2018), 4 quads"
formation:
  n: 4
payload:
  mass: 1.0
plant:
  model: rigid
initial:
  quad_positions: null
controller:
  kind: rigid_geometric
