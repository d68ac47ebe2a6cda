"""Shared helpers of the plotting scripts: readers for the project's CSV files
and the stick-figure kinematics of the 5-link biped.

The kinematics mirror include/biped/model.h (CONVENTIONS.md): q are relative
joint angles, theta_k = q1 + ... + qk from the upward vertical, positive
clockwise; the stance leg and torso point up the chain, the swing leg down.
tests/plotting_test checks them against inspect_model.
"""
import csv
import math
import sys

# Table 1 link lengths (m).
CALF_M = 0.38
THIGH_M = 0.39
TORSO_M = 0.80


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


def fail(error):
    """Prints an InputError on one line and exits 2 (the project's usage code)."""
    print(f"{sys.argv[0].split('/')[-1]}: {error}", file=sys.stderr)
    sys.exit(2)
