#!/usr/bin/python3
"""optimize_gait over a grid of N and vd on one or more flagfiles (the literal
problem data/paper_gait.flags and the experiments' data/experiment_gait.flags
by default): one line per run with whether it converged (exit 0: every
tolerance met, the contact checks hold; else which failed), J1, the continuation's stages and
iterations, the solve's wall time, the swing foot's lowest point on the
interpolant (1 ms) and its vertical velocity at touchdown; then the runs that
failed.

  /usr/bin/python3 tools/experiments/gait_sweep.py    # N = 20..200 x vd = 0.3..1.0, both flagfiles
  /usr/bin/python3 tools/experiments/gait_sweep.py --N_list=50,100,200 --vd_list=0.5 \\
      --flagfile=data/experiment_gait.flags          # the README's N-independence

Needs build/tools/optimize_gait (tools/scripts/build.sh).  Runs --jobs solves at
a time (the wall times are each solve's own, on a loaded machine longer).  Exits
1 if any run failed, 2 on a bad flag (one line naming it).
"""
import concurrent.futures
import os
import re
import subprocess
import sys

from biped_experiments import cli
from biped_experiments.runner import ExperimentError, tool_path

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DEFAULT_FLAGFILES = "data/paper_gait.flags,data/experiment_gait.flags"

# What optimize_gait prints (tools/optimize_gait.cc).
PATTERNS = {
    "J1": r"^J1 = (\S+)$",
    "stages": r"^stages = (\d+),",
    "iterations": r"^stages = \d+, iterations = (\d+),",
    "time_s": r"^stages = .*, wall time = (\S+) s$",
    "lowest_m": r"lowest on the interpolant \(1 ms\)\s+(\S+) m",
    "touchdown_vy": r"vertical velocity at touchdown\s+(\S+) m/s",
}


def int_list(flag, text):
    try:
        values = [int(x) for x in text.split(",")]
    except ValueError:
        cli.flag_error(flag, f"'{text}' is not a comma-separated list of integers")
    if any(v < 4 or v % 2 for v in values):
        cli.flag_error(flag, "every N must be even and >= 4")
    return values


def solve(optimize_gait, flagfile, n, vd, coarse_n, hold_crossed_rows=False):
    """One optimize_gait run: {"exit", and the PATTERNS it printed}."""
    args = [optimize_gait, f"--flagfile={flagfile}", f"--N={n}", f"--vd={vd:g}"]
    if 0 < coarse_n < n:
        args.append(f"--coarse_start_N={coarse_n}")
    if hold_crossed_rows:
        args.append("--hold_crossed_rows")
    done = subprocess.run(args, capture_output=True, text=True, cwd=ROOT)
    if done.returncode == 2:
        raise ExperimentError(f"{' '.join(args)}: {done.stderr.strip()}")
    row = {"exit": done.returncode,
           "why": "tolerances" if "tolerances not met" in done.stderr else
                  "contact" if "contact assumption" in done.stderr else ""}
    for key, pattern in PATTERNS.items():
        match = re.search(pattern, done.stdout, re.MULTILINE)
        row[key] = match.group(1) if match else "-"
    return row


def main():
    parser = cli.FlagParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--N_list", default="20,50,100,150,200",
                        help="numbers of intervals N (comma-separated, even)")
    parser.add_argument("--vd_list", default="0.3,0.4,0.5,0.6,0.7,0.8,0.9,1.0",
                        help="desired speeds vd, m/s (comma-separated)")
    parser.add_argument("--flagfile", default=DEFAULT_FLAGFILES,
                        help="optimize_gait flagfiles (comma-separated, relative to the "
                             "repository)")
    parser.add_argument("--coarse_start_N", type=int, default=0,
                        help="optimize_gait --coarse_start_N for every N above it (stages, "
                             "iterations and time are then the final solve's, without the "
                             "coarse one; 0: off)")
    parser.add_argument("--hold_crossed_rows", action="store_true",
                        help="optimize_gait --hold_crossed_rows for every solve (README, "
                             "\"Speed\")")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="solves at a time")
    parser.add_argument("--build_dir", default=os.path.join(ROOT, "build"))
    args = parser.parse_args()
    grids = int_list("N_list", args.N_list)
    speeds = cli.positive_list("vd_list", args.vd_list)
    flagfiles = args.flagfile.split(",")
    for flagfile in flagfiles:
        if not os.path.isfile(os.path.join(ROOT, flagfile)):
            cli.flag_error("flagfile", f"{flagfile}: no such file")
    cli.at_least_one("jobs", args.jobs)
    if args.coarse_start_N != 0 and (args.coarse_start_N < 4 or args.coarse_start_N % 2):
        cli.flag_error("coarse_start_N", "must be 0 or even and >= 4")
    try:
        optimize_gait = tool_path(args.build_dir, "optimize_gait")
    except ExperimentError as error:
        cli.flag_error("build_dir", str(error))

    cases = [(f, n, vd) for f in flagfiles for vd in speeds for n in grids]
    print(f"{'flagfile':<28} {'N':>4} {'vd':>4} {'converged':>9} {'J1':>10} {'stages':>6} "
          f"{'iterations':>10} {'time s':>7} {'lowest m':>10} {'vy_td m/s':>9}")
    failed = []
    with concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = [pool.submit(solve, optimize_gait, *case, args.coarse_start_N,
                               args.hold_crossed_rows)
                   for case in cases]
        for (flagfile, n, vd), future in zip(cases, futures):
            try:
                r = future.result()
            except ExperimentError as error:
                print(f"gait_sweep: {error}", file=sys.stderr)
                sys.exit(1)
            converged = r["exit"] == 0
            if not converged:
                failed.append(f"{flagfile} N={n} vd={vd:g} (exit {r['exit']}: {r['why']})")
            j1 = f"{float(r['J1']):.6f}" if r["J1"] != "-" else "-"
            print(f"{flagfile:<28} {n:>4} {vd:>4g} {'yes' if converged else 'NO':>9} {j1:>10} "
                  f"{r['stages']:>6} {r['iterations']:>10} {r['time_s']:>7} "
                  f"{r['lowest_m']:>10} {r['touchdown_vy']:>9}", flush=True)
    print(f"failed: {len(failed)} of {len(cases)}" + "".join(f"\n  {f}" for f in failed))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
