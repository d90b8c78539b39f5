locsolve: 1
name: robots6-free
description: |
  Six networked mobile robots in the plane (paper 000: Porta, Rull, Thomas, "Sensor
  Localization from Distance and Orientation Constraints", Sensors 16(7):1096, 2016,
  Sec. 5.1, Fig. 8). The distances are the squared ranges of matrix D1 of Fig. 9; the
  unmeasured pairs are [0, 10000], i.e. distance at most 100 m. Without orientation
  signs: the paper reports 8 solutions, the flips of the triangles sharing the segments
  R2R3, R2R4 and R2R6, isolated without any empty box.
dimension: 2
points: [R1, R2, R3, R4, R5, R6]
unknown_max: 100      # paper: 100 m, "larger than the sum of all the measured distances"

distances:            # D1 of Fig. 9, squared distances (m^2)
  - {pair: [R1, R2], squared: [57.99, 58.01]}
  - {pair: [R1, R3], squared: [52.99, 53.01]}
  - {pair: [R2, R3], squared: [40.99, 41.01]}
  - {pair: [R2, R4], squared: [52.99, 53.01]}
  - {pair: [R2, R5], squared: [51.99, 52.01]}
  - {pair: [R2, R6], squared: [52.99, 53.01]}
  - {pair: [R3, R4], squared: [57.99, 58.01]}
  - {pair: [R4, R6], squared: [49.99, 50.01]}
  - {pair: [R5, R6], squared: [36.99, 37.01]}

# Established independently of the solver: the three hinges R2R3, R2R4, R2R6 each flip
# freely, 2^3 = 8 realizations (tests/test_bnp_paper.py checks 8 distinct sign patterns;
# paper 000 Sec. 5.1: eight solutions and no empty box).
# certified: each midpoint trilateration meets every range strictly and is regular
# (tests/test_corpus_expectations.py), so each box proves feasible.
expect:
  status: complete
  solutions: 8
  max_empty_boxes: 0
  certified: all
