"""Angle arithmetic shared by the scenario generator and the bearing methods (numpy only)."""

from __future__ import annotations

import numpy as np


def wrap(angle):
    """Angles wrapped to [-pi, pi): the ``proj`` of eq. 1 of Piovan et al. 2013.

    By ``mod`` rather than ``arctan2(sin, cos)``, which rounds through the trigonometric
    functions and may return pi itself.
    """
    return np.mod(np.asarray(angle) + np.pi, 2.0 * np.pi) - np.pi
