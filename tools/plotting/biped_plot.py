"""Plotting helpers of the figure scripts: the biped drawn as a stick figure,
time-series sampling, atomic figure writes.

The readers, the kinematics and the protocol they share with the
non-plotting scripts live in tools/experiments/biped_experiments; importing
this module puts tools/experiments on sys.path for them.
"""
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                "experiments"))
from biped_experiments import files  # noqa: E402
from biped_experiments.kinematics import joint_positions  # noqa: E402

LEFT_LEG_COLOR = (0.1, 0.25, 0.75)
RIGHT_LEG_COLOR = (0.8, 0.2, 0.1)
TORSO_COLOR = (0.15, 0.15, 0.15)
# Rows of a time series at t = k * period are found within this tolerance (s);
# the simulator computes its grid as k times the control period.
GRID_TIME_TOLERANCE_S = 1e-9


def draw_robot(ax, q, origin, left_leg_in_stance, alpha=1.0, lw=1.0):
    """Draws one posture in the world frame, each leg in its own colour (the
    left leg is the stance leg when left_leg_in_stance), the torso in grey."""
    p = joint_positions(q, origin)
    stance_color, swing_color = ((LEFT_LEG_COLOR, RIGHT_LEG_COLOR) if left_leg_in_stance
                                 else (RIGHT_LEG_COLOR, LEFT_LEG_COLOR))
    chains = (([p["ankle"], p["knee"], p["hip"]], stance_color),
              ([p["hip"], p["swing_knee"], p["swing_foot"]], swing_color),
              ([p["hip"], p["top"]], TORSO_COLOR))
    for chain, color in chains:
        ax.plot([c[0] for c in chain], [c[1] for c in chain], "-", color=color, alpha=alpha,
                lw=lw)
    return p


def rows_at_period(t, period_s):
    """Indices of the first row at each t = k * period_s (k = 0, 1, ...) up to
    the last row; where no row lies on the grid, the last row before it."""
    indices = []
    k = 0
    row = 0
    while k * period_s <= t[-1] + GRID_TIME_TOLERANCE_S:
        target = k * period_s
        while row + 1 < len(t) and t[row + 1] <= target + GRID_TIME_TOLERANCE_S and \
                t[row] < target - GRID_TIME_TOLERANCE_S:
            row += 1
        indices.append(row)
        k += 1
    return indices


def draw_stick(ax, q, origin=(0.0, 0.0), color="k", alpha=1.0, lw=1.0):
    """Draws one posture: stance leg, torso and swing leg."""
    p = joint_positions(q, origin)
    stance = [p["ankle"], p["knee"], p["hip"]]
    swing = [p["hip"], p["swing_knee"], p["swing_foot"]]
    torso = [p["hip"], p["top"]]
    for chain, style in ((stance, "-"), (swing, "--"), (torso, "-")):
        ax.plot([c[0] for c in chain], [c[1] for c in chain], style, color=color, alpha=alpha,
                lw=lw)
    return p


def interpolate(ts, values, t):
    """Linear interpolation of a column at time t (ts increasing)."""
    if t <= ts[0]:
        return values[0]
    if t >= ts[-1]:
        return values[-1]
    lo, hi = 0, len(ts) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if ts[mid] <= t:
            lo = mid
        else:
            hi = mid
    s = (t - ts[lo]) / (ts[hi] - ts[lo])
    return values[lo] + s * (values[hi] - values[lo])


save_figure_atomically = files.save_figure_atomically  # the figures' writer
