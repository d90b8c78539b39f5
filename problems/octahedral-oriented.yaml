locsolve: 1
name: octahedral-oriented
description: |
  Forward position analysis of an octahedral (3-3) parallel manipulator (paper 000: Porta,
  Rull, Thomas, "Sensor Localization from Distance and Orientation Constraints", Sensors
  16(7):1096, 2016, Sec. 5.2). Equilateral base P1, P2, P3 with side 12 and platform P4, P5,
  P6 with side 6; exact leg lengths d14 = 19.8, d24 = 18, d25 = 18, d35 = 17, d36 = 14.9,
  d16 = 17.8. With the six orientation signs of Sec. 5.2, sigma_{a,b,c,i,k} = -1 read as
  face {Pa, Pb, Pc} and apexes Pi, Pk on the same side of its plane, only the preferred
  pose of Fig. 12 remains.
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

orientations:   # sigma_{a,b,c,i,k} = -1: apexes Pi, Pk on the same side of plane PaPbPc
  - {face: [P1, P2, P4], apexes: [P5, P6], sign: same}
  - {face: [P2, P4, P5], apexes: [P1, P3], sign: same}
  - {face: [P2, P3, P5], apexes: [P4, P6], sign: same}
  - {face: [P3, P5, P6], apexes: [P1, P2], sign: same}
  - {face: [P1, P3, P6], apexes: [P4, P5], sign: same}
  - {face: [P1, P4, P6], apexes: [P2, P3], sign: same}

# Established independently of the solver: of the six Cartesian poses (multi-start
# Gauss-Newton) exactly two realize all six signs as printed (tests/test_bnp_paper.py).
# The paper reports one; see the closing note of issue 3.
# certified: every solution is regular (the Jacobian of the measured pairs has full rank at
# each configuration, tests/test_corpus_expectations.py), so each box proves unique.
expect:
  status: complete
  solutions: 2
  certified: all
