"""Readers and writers of the project's files (docs/conventions.md §7-8): gait
and simulation CSVs with '# key=value' header lines, JSON documents, and
atomic writes.  A missing or malformed file is an InputError naming it."""
import csv
import json
import os
import subprocess
import sys

JOINTS = range(1, 6)
# The gait file's columns (docs/conventions.md §7).
GAIT_COLUMNS = ["t"] + [f"{s}{i}" for s in ("q", "qd", "qdd", "u") for i in JOINTS]
# The simulation time series' columns the figures read (docs/conventions.md §7
# and §8, include/biped/simulation_output.h).
SIMULATION_COLUMNS = (["t", "stance"] + [f"{s}{i}" for s in ("q", "qd", "u") for i in JOINTS]
                      + ["hip_x", "hip_x_rel", "hip_vx", "xcop", "fx_ext", "pitch",
                         "pitch_rate", "stance_foot_x", "f1v", "com_x_rel", "com_vx"])


class InputError(Exception):
    """A missing or malformed input file; the message names it."""


def source_version(root):
    """git describe of the sources the runs were made with ('unknown' outside
    a git checkout)."""
    try:
        done = subprocess.run(["git", "-C", root, "describe", "--always", "--dirty"],
                              capture_output=True, text=True)
    except OSError:  # no git on the machine
        return "unknown"
    return done.stdout.strip() if done.returncode == 0 else "unknown"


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


def read_gait(path):
    """(header, columns) of a gait file."""
    return read_table(path, GAIT_COLUMNS)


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


def save_figure_atomically(fig, path, dpi):
    """Saves a matplotlib figure (format from path's extension) through a
    temporary file and a rename: never a half-written figure."""
    root, extension = os.path.splitext(path)
    tmp = f"{root}.tmp.{os.getpid()}{extension}"
    try:
        fig.savefig(tmp, dpi=dpi)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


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


def fail(error):
    """Prints an InputError on one line and exits 2 (the project's usage code)."""
    print(f"{os.path.basename(sys.argv[0])}: {error}", file=sys.stderr)
    sys.exit(2)
