#!/usr/bin/python3
"""Solves the paper's gait problem from the plain interpolation and from K
randomly perturbed initial guesses, and says whether they reach the same
local minimum (J1 within 1e-4 relative).

  /usr/bin/python3 tools/experiments/gait_perturbation_study.py [--seeds=5] \\
      [--optimize_gait=build/tools/optimize_gait]

The gait problem is biped_experiments.protocol.PAPER_GAIT_FLAGS.  A bad flag:
one line naming it, exit 2.
"""
import os
import re
import subprocess
import sys

from biped_experiments import cli, protocol

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

SAME_MINIMUM_RELATIVE = 1e-4


def solve(binary, extra):
    flagfile = os.path.join(ROOT, protocol.PAPER_GAIT_FLAGS)
    out = subprocess.run([binary, f"--flagfile={flagfile}"] + extra,
                         capture_output=True, text=True)
    if out.returncode not in (0, 1):
        sys.exit(f"{binary} {' '.join(extra)}: exit {out.returncode}: {out.stderr.strip()}")
    j1 = float(re.search(r"^J1 = (\S+)", out.stdout, re.M).group(1))
    t = float(re.search(r"^T = (\S+) s", out.stdout, re.M).group(1))
    wall = float(re.search(r"wall time = (\S+) s", out.stdout).group(1))
    return out.returncode == 0, j1, t, wall


def main():
    parser = cli.FlagParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--optimize_gait", default="build/tools/optimize_gait")
    parser.add_argument("--perturb_q_rad", type=float, default=0.05)
    parser.add_argument("--perturb_u_nm", type=float, default=10.0)
    parser.add_argument("--perturb_t_fraction", type=float, default=0.1)
    args = parser.parse_args()
    cli.at_least_one("seeds", args.seeds)
    runs = [("interpolation", solve(args.optimize_gait, []))]
    for seed in range(args.seeds):
        runs.append((f"seed {seed}", solve(args.optimize_gait, [
            f"--perturb_seed={seed}", f"--perturb_q_rad={args.perturb_q_rad}",
            f"--perturb_u_nm={args.perturb_u_nm}",
            f"--perturb_t_fraction={args.perturb_t_fraction}"])))
    reference = runs[0][1][1]
    print("| start | converged | J1 | rel. to interpolation | T (s) | wall (s) |")
    print("|---|---|---|---|---|---|")
    for name, (ok, j1, t, wall) in runs:
        print(f"| {name} | {'yes' if ok else 'NO'} | {j1:.10f} | {abs(j1 - reference) / reference:.1e} "
              f"| {t:.6f} | {wall:.3f} |")
    same = all(ok and abs(j1 - reference) <= SAME_MINIMUM_RELATIVE * reference
               for _, (ok, j1, _, _) in runs)
    print(f"\nsame local minimum (J1 within {SAME_MINIMUM_RELATIVE:g} relative): "
          f"{'yes' if same else 'NO'}")


if __name__ == "__main__":
    main()
