locsolve: 1
name: line5
description: |
  Five points on a line (dimension 1), the one-dimensional case of paper 000 (Sec. 4.2,
  Algorithm 1: after q - 1 projections every problem is points on a line; Porta, Rull,
  Thomas, Sensors 16(7):1096, 2016). Truth x = 0, 2, 5, 9, 10 for A..E. Measured: the
  chain A-B, B-C, C-D, D-E and the chord A-C, exact. The chord fixes B between A and C;
  the links C-D and D-E can each be reflected about C and D: 2 x 2 = 4 configurations up to
  a reflection of the whole line.
dimension: 1
points: [A, B, C, D, E]
distances:
  - {pair: [A, B], value: 2}
  - {pair: [B, C], value: 3}
  - {pair: [C, D], value: 4}
  - {pair: [D, E], value: 1}
  - {pair: [A, C], value: 5}
truth: {A: [0], B: [2], C: [5], D: [9], E: [10]}

# Established independently of the solver (tests/test_corpus_expectations.py): brute-force
# enumeration of the 2^4 signs of the chain links (x_k - x_j = +-d), filtered by the chord and
# counted up to reflection, gives 4 distinct distance matrices; the truth is one of them.
# certified: every configuration is regular and the integer data are exactly consistent
# (tests/test_corpus_expectations.py), so each box proves unique.
expect:
  status: complete
  solutions: 4
  truth_in_solution: true
  certified: all
