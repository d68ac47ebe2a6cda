"""Shared helpers of the plotting and report scripts: readers for the
project's CSV and JSON files, atomic writes, and the stick-figure kinematics
of the 5-link biped.

The kinematics mirror include/biped/model.h (docs/conventions.md): q are relative
joint angles, theta_k = q1 + ... + qk from the upward vertical, positive
clockwise; the stance leg and torso point up the chain, the swing leg down.
tests/report_test.py checks them against inspect_model.
"""
import csv
import json
import math
import os
import sys

# Table 1 link lengths (m).
CALF_M = 0.38
THIGH_M = 0.39
TORSO_M = 0.80

JOINTS = range(1, 6)
# The simulation time series' columns the figures read (docs/conventions.md and
# include/biped/simulation_output.h).
SIMULATION_COLUMNS = (["t", "stance"] + [f"{s}{i}" for s in ("q", "qd", "u") for i in JOINTS]
                      + ["hip_x", "hip_x_rel", "hip_vx", "xcop", "fx_ext", "pitch",
                         "pitch_rate", "stance_foot_x", "f1v"])
GAIT_COLUMNS = ["t"] + [f"{s}{i}" for s in ("q", "qd", "qdd", "u") for i in JOINTS]

LEFT_LEG_COLOR = (0.1, 0.25, 0.75)
RIGHT_LEG_COLOR = (0.8, 0.2, 0.1)
TORSO_COLOR = (0.15, 0.15, 0.15)
# Rows of a time series at t = k * period are found within this tolerance (s);
# the simulator computes its grid as k times the control period.
GRID_TIME_TOLERANCE_S = 1e-9


class InputError(Exception):
    """A missing or malformed input file; the message names it."""


def read_table(path, required):
    """Reads a CSV with '# key=value' header lines.  Returns (header dict,
    dict column -> list).  Numeric columns become floats."""
    header = {}
    try:
        with open(path, newline="") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}")
    body = []
    first_data_line = 0
    for number, line in enumerate(lines, start=1):
        if line.startswith("#"):
            key, _, value = line.lstrip("# ").partition("=")
            header[key.strip()] = value.strip()
        elif line.strip():
            if not body:
                first_data_line = number
            body.append(line)
    if not body:
        raise InputError(f"{path}: no column header row")
    rows = list(csv.reader(body))
    names = rows[0]
    for name in required:
        if name not in names:
            raise InputError(f"{path}:{first_data_line}: missing column '{name}'")
    columns = {name: [] for name in names}
    for offset, row in enumerate(rows[1:], start=1):
        number = first_data_line + offset
        if len(row) != len(names):
            raise InputError(f"{path}:{number}: expected {len(names)} fields, got {len(row)}")
        for name, value in zip(names, row):
            if name == "stance":
                columns[name].append(value)
                continue
            try:
                columns[name].append(float(value))
            except ValueError:
                raise InputError(f"{path}:{number}: column '{name}': '{value}' is not a number")
    if len(rows) < 2:
        raise InputError(f"{path}: no data rows")
    return header, columns


def joint_positions(q, origin=(0.0, 0.0)):
    """World positions of ankle, knee, hip, torso top, swing knee, swing foot
    for relative angles q (5) with the stance ankle at origin."""
    theta = []
    total = 0.0
    for angle in q:
        total += angle
        theta.append(total)
    def unit(a):
        return (math.sin(a), math.cos(a))
    ax, ay = origin
    e = [unit(a) for a in theta]
    knee = (ax + CALF_M * e[0][0], ay + CALF_M * e[0][1])
    hip = (knee[0] + THIGH_M * e[1][0], knee[1] + THIGH_M * e[1][1])
    top = (hip[0] + TORSO_M * e[2][0], hip[1] + TORSO_M * e[2][1])
    swing_knee = (hip[0] - THIGH_M * e[3][0], hip[1] - THIGH_M * e[3][1])
    foot = (swing_knee[0] - CALF_M * e[4][0], swing_knee[1] - CALF_M * e[4][1])
    return {"ankle": (ax, ay), "knee": knee, "hip": hip, "top": top,
            "swing_knee": swing_knee, "swing_foot": foot}


def relative_from_absolute(theta):
    """q from absolute link angles: q1 = theta1, qk = theta_k - theta_(k-1)."""
    return [theta[0]] + [theta[k] - theta[k - 1] for k in range(1, len(theta))]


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


def read_json(path):
    """Reads one JSON document; a missing or malformed file is an InputError
    that names it."""
    try:
        with open(path) as f:
            text = f.read()
    except OSError as e:
        raise InputError(f"{path}: cannot read: {e.strerror}")
    try:
        return json.loads(text)
    except ValueError as e:
        raise InputError(f"{path}: not valid JSON: {e}")


def write_text_atomically(path, text):
    """Writes text to path through a temporary file in the same folder and a
    rename, so that a reader never sees a half-written file."""
    tmp = f"{path}.tmp.{os.getpid()}"
    try:
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def save_figure_atomically(fig, path, dpi):
    """Saves a matplotlib figure (format from path's extension) atomically."""
    root, extension = os.path.splitext(path)
    tmp = f"{root}.tmp.{os.getpid()}{extension}"
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def length_text(m):
    """A small length for a reader: in m with an exponent below 0.1 mm, else
    in mm."""
    return f"{m:.1e} m" if abs(m) < 1e-4 else f"{1000 * m:.3g} mm"


def fail(error):
    """Prints an InputError on one line and exits 2 (the project's usage code)."""
    print(f"{sys.argv[0].split('/')[-1]}: {error}", file=sys.stderr)
    sys.exit(2)
