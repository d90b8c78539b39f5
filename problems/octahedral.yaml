locsolve: 1
name: octahedral
description: |
  Forward position analysis of an octahedral (3-3) parallel manipulator (paper 000: Porta,
  Rull, Thomas, "Sensor Localization from Distance and Orientation Constraints", Sensors
  16(7):1096, 2016, Sec. 5.2). Equilateral base P1, P2, P3 with side 12 and platform P4, P5,
  P6 with side 6; exact leg lengths d14 = 19.8, d24 = 18, d25 = 18, d35 = 17, d36 = 14.9,
  d16 = 17.8. The paper reports six poses of the platform relative to the base.
dimension: 3
points: [P1, P2, P3, P4, P5, P6]
# The three unmeasured pairs (P1-P5, P2-P6, P3-P4) are at most 24 by the triangle
# inequality (e.g. d26 <= d24 + d46); 100 is a safe, round upper bound.
unknown_max: 100

distances:
  # base, side 12
  - {pair: [P1, P2], value: 12}
  - {pair: [P1, P3], value: 12}
  - {pair: [P2, P3], value: 12}
  # platform, side 6
  - {pair: [P4, P5], value: 6}
  - {pair: [P4, P6], value: 6}
  - {pair: [P5, P6], value: 6}
  # legs
  - {pair: [P1, P4], value: 19.8}
  - {pair: [P2, P4], value: 18}
  - {pair: [P2, P5], value: 18}
  - {pair: [P3, P5], value: 17}
  - {pair: [P3, P6], value: 14.9}
  - {pair: [P1, P6], value: 17.8}

# Established independently of the solver: multi-start Gauss-Newton on the Cartesian
# equations finds six distinct distance matrices (tests/test_bnp_paper.py, octahedral_poses).
# The box bounds are the paper's own counts (Sec. 5.2: 23 boxes, 6 of them empty).
# certified: every solution is regular (the Jacobian of the measured pairs has full rank at
# each configuration, tests/test_corpus_expectations.py), so each box proves unique.
expect:
  status: complete
  solutions: 6
  max_boxes: 23
  max_empty_boxes: 6
  certified: all
