"""Reductions of a box of squared-distance ranges that never cut away a solution.

Pipeline of Porta et al. 2016, Sec. 4: bound smoothing (`smoothing`), projection along an axis with
monotonicity analysis and back-projection (`projection`), 1-D range reduction with orientation
signs on the line (`line`), iterated over the projection combinations (`contract`).
"""
