"""Proofs about solution boxes, apart from the search that finds them (Porta et al. 2016 end
their pipeline with the embedding; what is proved of each box is ours).

- :mod:`~locsolve.certify.certificate`: :func:`certify` and the argument of each kind
  (``unique``, ``feasible``, ``no``), over
  :mod:`~locsolve.certify.kinds` (the kinds and :class:`Certificate`),
  :mod:`~locsolve.certify.checks` (rigorous checks of a configuration or a coordinate box),
  :mod:`~locsolve.certify.system` (the square system: Krawczyk existence and uniqueness, the
  gauge), :mod:`~locsolve.certify.witness` (witnesses of interval data pulled into the box,
  flips for the signs) and :mod:`~locsolve.certify.exact` (the certificate of exact data);
- :mod:`~locsolve.certify.algebraic`: exact witnesses (rationals and towers of square roots)
  for exact data;
- :mod:`~locsolve.certify.gauge`: one frame for the solutions of a solve (with the roles
  given, the frame of the square system too), and what moving a certificate into it costs;
- :mod:`~locsolve.certify.motion`: how far a rigid motion computed in floating point moves an
  enclosure.

The interval arithmetic they use is :mod:`locsolve.bounds.interval`'s, the tolerances
:mod:`locsolve.numerics`'.
"""

from locsolve.certify.certificate import FEASIBLE, KINDS, NO, UNIQUE, Certificate, certify
from locsolve.certify.gauge import carried_radius, gauge_solution, roles, to_gauge
from locsolve.certify.motion import moved_radius

__all__ = ["FEASIBLE", "KINDS", "NO", "UNIQUE", "Certificate", "carried_radius", "certify",
           "gauge_solution", "moved_radius", "roles", "to_gauge"]
