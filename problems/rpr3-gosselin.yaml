locsolve: 1
name: rpr3-gosselin
description: |
  Forward kinematics of a planar 3-RPR parallel robot as a distance problem: three base
  joints A1, A2, A3, three platform joints B1, B2, B3, the base and platform triangles and
  the three leg lengths exact (6 points, 9 = 2n - 3 distances, minimally rigid). Dimensions
  of the example with six real assembly modes that is used throughout the 3-RPR literature
  (commonly traced to C. M. Gosselin, J. Sefrioui, M. J. Richard, Mech. Mach. Theory 27(2),
  1992; the forward kinematics and its distance formulation are reviewed in N. Rojas,
  F. Thomas, "The forward kinematics of 3-RPR planar robots: a review and a distance-based
  formulation", IEEE Trans. Robot. 27(1):143-150, 2011, ref. 9 of paper 000, Sec. 1): base
  A1 = (0, 0), A2 = (15.91, 0), A3 = (0, 10); platform B1B2 = 17.04, B1B3 = 20.84 with the
  angle B2-B1-B3 = 0.882 rad; legs A1B1 = 14.98, A2B2 = 15.38, A3B3 = 12. The six modes are
  re-counted in tests/test_corpus_expectations.py, not taken on trust.
  Distances alone cannot tell the platform from its mirror image, so the realizations are
  the six assembly modes of the platform as built plus the two of its mirror image: 8.
dimension: 2
points: [A1, A2, A3, B1, B2, B3]
unknown_max: 100      # every unmeasured pair is below 36 (a leg plus a platform side, e.g. A1B1 + B1B3)

distances:
  # base triangle: A1A2 = 15.91, A1A3 = 10, A2A3 = hypot(15.91, 10) = 18.791703
  - {pair: [A1, A2], value: 15.91}
  - {pair: [A1, A3], value: 10}
  - {pair: [A2, A3], value: 18.791703}
  # platform triangle: B2B3 = sqrt(17.04^2 + 20.84^2 - 2 17.04 20.84 cos 0.882) = 16.529998
  - {pair: [B1, B2], value: 17.04}
  - {pair: [B1, B3], value: 20.84}
  - {pair: [B2, B3], value: 16.53}
  # legs
  - {pair: [A1, B1], value: 14.98}
  - {pair: [A2, B2], value: 15.38}
  - {pair: [A3, B3], value: 12}

# Established independently of the solver (tests/test_corpus_expectations.py): multi-start
# Newton on the Cartesian equations of B1, B2, B3 with the base fixed finds 8 distinct
# distance matrices; multi-start Newton on the pose (x, y, phi) of the platform as built
# finds the 6 assembly modes of the literature, and of its mirror image 2.
# certified: every solution is regular (the Jacobian of the measured pairs has full rank at
# each configuration, tests/test_corpus_expectations.py), so each box proves unique.
expect:
  status: complete
  solutions: 8
  certified: all
