# A payload on the table: m_t within ±50 % of its nominal value (the params config's m_t, before υt),
# over the reference velocities 2–50 mm/s; the friction at its nominal values.
defaults:
  - uncertainty_schema
  - _self_

name: payload
description: table mass ±50 % (payload), vr 2–50 mm/s
ranges:
  mt: {rel: 0.5}
  vr: [0.002, 0.05]   # m/s, reference velocity range
