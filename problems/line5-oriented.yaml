locsolve: 1
name: line5-oriented
description: |
  The five points on a line of line5.yaml (paper 000, Sec. 4.2, the one-dimensional case;
  Porta, Rull, Thomas, Sensors 16(7):1096, 2016) with one orientation sign: in dimension 1 a
  face is one point, and sigma_{C,B,D} = +1 says B and D lie on opposite sides of C (true for
  the truth x = 0, 2, 5, 9, 10). That fixes the reflection of C-D; D-E still flips: 2.
dimension: 1
points: [A, B, C, D, E]
distances:
  - {pair: [A, B], value: 2}
  - {pair: [B, C], value: 3}
  - {pair: [C, D], value: 4}
  - {pair: [D, E], value: 1}
  - {pair: [A, C], value: 5}
orientations:
  - {face: [C], apexes: [B, D], sign: opposite}
truth: {A: [0], B: [2], C: [5], D: [9], E: [10]}

# Established independently of the solver (tests/test_corpus_expectations.py): the 4
# enumerated configurations of line5, filtered by the sign of (x_B - x_C)(x_D - x_C), leave 2.
# certified: every configuration is regular and the integer data are exactly consistent
# (tests/test_corpus_expectations.py), so each box proves unique.
expect:
  status: complete
  solutions: 2
  truth_in_solution: true
  certified: all
