"""The gait library's index (docs/conventions.md, "The gait library"): a
folder of gait files, one per speed, and index.csv listing them.  read_index
checks the format; a missing or malformed index or gait file is an InputError
naming it."""
import math
import os

from biped_experiments import files

INDEX_FILE = "index.csv"
INDEX_COLUMNS = ["vd_mps", "T_s", "step_length_m", "J1", "sum_sq_torque_per_step",
                 "cot_torque_per_m", "cot_mech", "file"]

# Table 1 (docs/conventions.md §3): two calves, two thighs and the torso.
TOTAL_MASS_KG = 2 * 6.90 + 2 * 5.68 + 50.00
GRAVITY_MPS2 = 9.81


def gait_costs(header, columns):
    """(sum_sq_torque_per_step, cot_torque_per_m, cot_mech) of one gait file:
    the trapezoid rule over its nodes 0..N (dt = T/N) of u^T u and of
    sum_i |u_i qd_i| (qd the relative joint rates, on which u_i acts), the
    first divided by the step length, the second by m g d."""
    n = int(header["N"])
    dt = float(header["T"]) / n
    step = float(header["step_length"])
    sq = [sum(columns[f"u{i}"][j] ** 2 for i in files.JOINTS) for j in range(n + 1)]
    power = [sum(abs(columns[f"u{i}"][j] * columns[f"qd{i}"][j]) for i in files.JOINTS)
             for j in range(n + 1)]

    def trapezoid(f):
        return dt * (0.5 * f[0] + sum(f[1:n]) + 0.5 * f[n])
    sum_sq = trapezoid(sq)
    return sum_sq, sum_sq / step, trapezoid(power) / (TOTAL_MASS_KG * GRAVITY_MPS2 * step)


def read_index(folder):
    """[{column: value}] of folder/index.csv, numbers as floats and 'path' the
    gait file's path; checks the header row, vd strictly ascending, and that
    every gait file exists and reads (files.read_gait)."""
    path = os.path.join(folder, INDEX_FILE)
    try:
        with open(path) as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise files.InputError(f"{path}: cannot read: {e.strerror}")
    body = [(number, line) for number, line in enumerate(lines, start=1)
            if not line.startswith("#")]
    if not body or body[0][1] != ",".join(INDEX_COLUMNS):
        raise files.InputError(f"{path}: expected the header row '{','.join(INDEX_COLUMNS)}'")
    rows = []
    for number, line in body[1:]:
        cells = line.split(",")
        if len(cells) != len(INDEX_COLUMNS):
            raise files.InputError(f"{path}:{number}: expected {len(INDEX_COLUMNS)} fields, "
                                   f"got {len(cells)}")
        row = {}
        for name, cell in zip(INDEX_COLUMNS[:-1], cells[:-1]):
            try:
                value = float(cell)
            except ValueError:
                raise files.InputError(f"{path}:{number}: {name}: '{cell}' is not a number")
            if not math.isfinite(value):
                raise files.InputError(f"{path}:{number}: {name}: '{cell}' is not finite")
            row[name] = value
        if row["vd_mps"] <= 0:
            raise files.InputError(f"{path}:{number}: vd_mps must be > 0")
        if rows and row["vd_mps"] <= rows[-1]["vd_mps"]:
            raise files.InputError(f"{path}:{number}: vd_mps not strictly ascending")
        row["file"] = cells[-1]
        row["path"] = os.path.join(folder, cells[-1])
        files.read_gait(row["path"])
        rows.append(row)
    if not rows:
        raise files.InputError(f"{path}: no gaits")
    return rows
