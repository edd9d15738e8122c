# Fig. 26 (beyond the paper): the design atlas. System β under PID over the five
# design dimensions of Figs. 3–11 at once — the gains kp, kd, ki and the FI
# scalings υk, υc — 1.35e8 grid points, the stable flag alone (one byte per
# point, compiled Routh–Hurwitz). The figure shows the stable fraction along
# each dimension and 2-D slices, read lazily from the store. `make atlas`.
defaults:
  - figure_schema
  - _self_

name: fig26
title: Design atlas of System β under PID
caption: >-
  Stable share of System β (PID, v_r = 10 mm/s) over 1.35e8 designs: 161 kp ×
  161 kd × 25 ki × 13 υk × 16 υc on log grids. Top: the stable share along each
  dimension, over all values of the other four. Middle and bottom: slices of the
  kp–kd plane and of the design and gain planes, the share of the other
  dimensions where stable, and the designs of Figs. 9–10 marked.
analysis: routh
plot: atlas
systems: [beta]
# kp–kd is the plane of the slices (and of Figs. 3, 9, 12); ki, υk, υc are family dimensions.
# The kp and kd axes are Fig. 9's, point for point (a claim compares the slices with it).
plane: [kp, kd]
axes:
  ki: {scale: log, start: 1.0e3, stop: 1.0e9, num: 25}
  uk: {scale: log, start: 1.0e-2, stop: 1.0e2, num: 13}
  uc: {scale: log, start: 1.0e-2, stop: 1.0e3, num: 16}
  kp: {scale: log, start: 1.0e3, stop: 1.0e7, num: 161}
  kd: {scale: log, start: 1.0, stop: 1.0e4, num: 161}
# one block (a dask task, a zarr chunk) per ki value: 13 × 16 × 161 × 161 = 5.4e6 points, 5.4 MB
chunk_points: 5400000
# raised explicitly for this config: 1.35e8 points (the disk and memory checks still apply)
max_points: 200000000
