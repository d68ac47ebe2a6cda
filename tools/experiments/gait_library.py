#!/usr/bin/python3
"""The gait library: the experiments' gait (data/experiment_gait.flags, only
--vd changed) at vd = vd_min, vd_min + vd_step, ..., vd_max, each solved by
optimize_gait warm-started from its neighbour's gait (--init_gait,
continuation in vd), into one folder with an index (docs/conventions.md,
"The gait library").

  /usr/bin/python3 tools/experiments/gait_library.py      # data/gait_library, 0.3..1.0 by 0.05

The speed of the flagfile (0.5 m/s) is solved first from the plain
interpolation, then two chains run outward from it, one up and one down, in
parallel.  Every gait must pass optimize_gait's tolerances and contact checks
(exit 0) and the checks below (check_gait); then all files are written at once
(a temporary folder in --out_dir's parent, renamed file by file), so a failure
leaves --out_dir as it was.  Prints one line per gait and the wall time of the
whole library.  Exits 1 if a gait fails, 2 on a bad flag (one line naming it).
"""
import concurrent.futures
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

from biped_experiments import cli, files, library
from biped_experiments.runner import ExperimentError, tool_path

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# What optimize_gait prints (tools/optimize_gait.cc).
PATTERNS = {
    "min_f1v": r"min stance f1v\s+(\S+) N",
    "impulse_y": r"impact impulse\s+\(\S+, (\S+)\) N\*s",
    "old_foot_vy": r"old stance foot after\s+\(\S+, (\S+)\) m/s",
    "iterations": r"^stages = \d+, iterations = (\d+),",
    "stages": r"^stages = (\d+),",
    "time_s": r"^stages = .*, wall time = (\S+) s$",
}

# The tolerances of optimize_gait (GaitProblemOptions), checked again on the
# file's header.
DYNAMICS_TOLERANCE_NM = 1e-6
PERIODICITY_TOLERANCE = 1e-8


def file_name(vd):
    return f"gait_vd{vd:.2f}.csv"


def speeds(vd_min, vd_max, vd_step):
    """The grid vd_min + k vd_step up to vd_max, at two decimals."""
    count = int(math.floor((vd_max - vd_min) / vd_step + 1e-9)) + 1
    return [round(vd_min + k * vd_step, 2) for k in range(count)]


def flag_value(flagfile, name):
    """The value of --name= in a flagfile, or None."""
    with open(flagfile) as f:
        for line in f:
            if line.startswith(f"--{name}="):
                return line.strip().split("=", 1)[1]
    return None


def solve(optimize_gait, flagfile, vd, out, init=None, init_duration="scaled", rho_scale=1.0,
          hold_crossed_rows=False):
    """One optimize_gait run; returns what it printed (PATTERNS) or raises
    ExperimentError with the reason."""
    args = [optimize_gait, f"--flagfile={flagfile}", f"--vd={vd:.2f}", f"--out={out}"]
    if hold_crossed_rows:
        args.append("--hold_crossed_rows")
    if init:
        args += [f"--init_gait={init}", f"--init_gait_duration={init_duration}",
                 f"--initial_rho_scale={rho_scale:g}"]
    done = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        raise ExperimentError(f"vd = {vd:.2f}: {' '.join(args)}: exit {done.returncode}: "
                              f"{done.stderr.strip()}")
    row = {}
    for key, pattern in PATTERNS.items():
        match = re.search(pattern, done.stdout, re.MULTILINE)
        if not match:
            raise ExperimentError(f"vd = {vd:.2f}: no '{key}' in optimize_gait's output")
        row[key] = float(match.group(1))
    return row


def check_gait(vd, header, printed):
    """The physical checks of every gait (README, "The gait library"); raises
    ExperimentError naming the first that fails."""
    def need(ok, what):
        if not ok:
            raise ExperimentError(f"vd = {vd:.2f}: {what}")
    min_force = float(header.get("min_normal_force_n", "0"))
    need(printed["min_f1v"] > 0 and printed["min_f1v"] >= min_force - 1e-8,
         f"stance f1v {printed['min_f1v']} N at a node (needs > 0 and >= {min_force})")
    need(printed["impulse_y"] > 0, f"impact impulse y {printed['impulse_y']} N*s (needs > 0)")
    need(printed["old_foot_vy"] > 0,
         f"old stance foot after the impact at {printed['old_foot_vy']} m/s (needs upward)")
    need(float(header["min_swing_foot_interpolant_m"]) > 0,
         f"swing foot at {header['min_swing_foot_interpolant_m']} m on the interpolant")
    need(float(header["min_swing_foot_height_m"]) > 0,
         f"swing foot at {header['min_swing_foot_height_m']} m at a node")
    touchdown = float(header.get("touchdown_speed_mps", "0"))
    need(float(header["touchdown_vy_mps"]) <= -touchdown + 1e-8,
         f"touchdown at {header['touchdown_vy_mps']} m/s (needs <= -{touchdown})")
    need(float(header["dynamics_defect_nm"]) <= DYNAMICS_TOLERANCE_NM,
         f"dynamics defect {header['dynamics_defect_nm']} N*m")
    need(float(header["periodicity_error"]) <= PERIODICITY_TOLERANCE,
         f"periodicity error {header['periodicity_error']}")


def index_text(rows, flagfile):
    lines = ["# generated_by: tools/experiments/gait_library.py",
             f"# flagfile: {flagfile}",
             ",".join(library.INDEX_COLUMNS)]
    for r in rows:
        lines.append(",".join([f"{r['vd']:.2f}"] + [f"{float(r[k]):.17g}" for k in
                                                    ("T", "step", "J1", "sum_sq", "cot_u",
                                                     "cot_mech")] + [r["file"]]))
    return "\n".join(lines) + "\n"


def build(optimize_gait, flagfile, grid, start_vd, work, init_duration, rho_scale, log,
          hold_crossed_rows=False):
    """Solves every speed of grid into the folder work; returns the index rows
    in grid order."""
    def one(vd, init):
        out = os.path.join(work, file_name(vd))
        printed = solve(optimize_gait, flagfile, vd, out, init, init_duration, rho_scale,
                        hold_crossed_rows)
        header, columns = files.read_gait(out)
        check_gait(vd, header, printed)
        log(f"  vd = {vd:.2f}  T = {float(header['T']):.6f} s  J1 = {float(header['cost']):.8f}"
            f"  stages {int(printed['stages'])}, iterations {int(printed['iterations'])}, "
            f"{printed['time_s']:.3f} s" + (f"  (from {os.path.basename(init)})" if init else
                                             "  (cold)"))
        sum_sq, cot_u, cot_mech = library.gait_costs(header, columns)
        return {"vd": vd, "T": header["T"], "step": header["step_length"],
                "J1": header["cost"], "sum_sq": sum_sq, "cot_u": cot_u, "cot_mech": cot_mech,
                "file": file_name(vd)}

    def chain(sequence, init):
        rows = []
        for vd in sequence:
            rows.append(one(vd, init))
            init = os.path.join(work, file_name(vd))
        return rows

    centre = one(start_vd, None)
    first = os.path.join(work, file_name(start_vd))
    down = [vd for vd in reversed(grid) if vd < start_vd]
    up = [vd for vd in grid if vd > start_vd]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        futures = [pool.submit(chain, down, first), pool.submit(chain, up, first)]
        below, above = (f.result() for f in futures)
    return list(reversed(below)) + [centre] + above


def install(work, out_dir, names):
    """Moves the files of work onto out_dir (index last), removing the
    library's files there that are not in names."""
    os.makedirs(out_dir, exist_ok=True)
    for name in sorted(os.listdir(out_dir)):
        if re.fullmatch(r"gait_vd\d+\.\d\d\.csv", name) and name not in names:
            os.remove(os.path.join(out_dir, name))
    for name in names:
        os.replace(os.path.join(work, name), os.path.join(out_dir, name))


def main():
    parser = cli.FlagParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vd_min", type=float, default=0.3, help="lowest speed, m/s")
    parser.add_argument("--vd_max", type=float, default=1.0, help="highest speed, m/s")
    parser.add_argument("--vd_step", type=float, default=0.05, help="speed step, m/s")
    parser.add_argument("--flagfile", default="data/experiment_gait.flags",
                        help="optimize_gait flagfile of the problem (relative to the "
                             "repository or absolute); only --vd is changed")
    parser.add_argument("--out_dir", default=os.path.join(ROOT, "data", "gait_library"),
                        help="the library's folder (created if missing)")
    parser.add_argument("--build_dir", default=os.path.join(ROOT, "build"))
    parser.add_argument("--init_gait_duration", default="scaled", choices=["scaled", "gait"],
                        help="optimize_gait --init_gait_duration of the warm starts")
    parser.add_argument("--warm_rho_scale", type=float, default=1.0,
                        help="optimize_gait --initial_rho_scale of the warm starts (README, "
                             "\"The gait library\": stiffer first penalties take fewer "
                             "iterations but stop at feasible points that are not optima)")
    parser.add_argument("--hold_crossed_rows", action="store_true",
                        help="optimize_gait --hold_crossed_rows for every gait (README, "
                             "\"Speed\": lower optima at vd >= 0.85; the main job's library "
                             "is without it)")
    parser.add_argument("--quiet", action="store_true", help="print only the wall time")
    args = parser.parse_args()
    for flag in ("vd_min", "vd_max", "vd_step"):
        value = getattr(args, flag)
        if not (0 < value <= 5):
            cli.flag_error(flag, f"must be in (0, 5] m/s, got {value}")
    if not 0 < args.warm_rho_scale < float("inf"):
        cli.flag_error("warm_rho_scale", f"must be a finite number > 0, got {args.warm_rho_scale}")
    if args.vd_max < args.vd_min:
        cli.flag_error("vd_max", f"must be >= --vd_min = {args.vd_min}")
    for flag in ("vd_min", "vd_max", "vd_step"):
        value = getattr(args, flag)
        if abs(value * 100 - round(value * 100)) > 1e-9:
            cli.flag_error(flag, f"must have at most two decimals (the file names), got {value}")
    grid = speeds(args.vd_min, args.vd_max, args.vd_step)
    if abs(grid[-1] - args.vd_max) > 1e-9:
        cli.flag_error("vd_step", f"{args.vd_step} does not lead from {args.vd_min} to "
                                  f"{args.vd_max}")
    flagfile = args.flagfile if os.path.isabs(args.flagfile) else os.path.join(ROOT, args.flagfile)
    if not os.path.isfile(flagfile):
        cli.flag_error("flagfile", f"{args.flagfile}: no such file")
    vd_text = flag_value(flagfile, "vd")
    try:
        flag_vd = float(vd_text)
    except (TypeError, ValueError):
        cli.flag_error("flagfile", f"{args.flagfile}: no --vd=<number> line")
    start_vd = min(grid, key=lambda vd: (abs(vd - flag_vd), vd))
    out_parent = os.path.dirname(os.path.abspath(args.out_dir))
    if not os.path.isdir(out_parent):
        cli.flag_error("out_dir", f"{out_parent}: no such folder")
    if os.path.exists(args.out_dir) and not os.path.isdir(args.out_dir):
        cli.flag_error("out_dir", f"{args.out_dir}: not a folder")
    try:
        optimize_gait = tool_path(args.build_dir, "optimize_gait")
    except ExperimentError as error:
        cli.flag_error("build_dir", str(error))

    log = (lambda text: None) if args.quiet else (lambda text: print(text, flush=True))
    relative_flagfile = os.path.relpath(flagfile, ROOT)
    started = time.monotonic()
    work = tempfile.mkdtemp(prefix=".gait_library.", dir=out_parent)
    try:
        log(f"gait library: vd = {grid[0]:.2f} ... {grid[-1]:.2f} m/s ({len(grid)} gaits) on "
            f"{relative_flagfile}, from vd = {start_vd:.2f}")
        rows = build(optimize_gait, flagfile, grid, start_vd, work, args.init_gait_duration,
                     args.warm_rho_scale, log, args.hold_crossed_rows)
        files.write_text_atomically(os.path.join(work, library.INDEX_FILE),
                                    index_text(rows, relative_flagfile))
        install(work, args.out_dir, [r["file"] for r in rows] + [library.INDEX_FILE])
    except ExperimentError as error:
        print(f"gait_library: {error}", file=sys.stderr)
        sys.exit(1)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"gait library: {len(grid)} gaits in {time.monotonic() - started:.2f} s wall time "
          f"-> {args.out_dir}")


if __name__ == "__main__":
    main()
