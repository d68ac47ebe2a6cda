#!/usr/bin/python3
"""The RHC's E0-E3 (pinned foot, 6 s, the landing-clearance gait) over a grid of
horizons Tc (h = 1, control still every 10 ms), endpoint scales and q-dot weights
(Sf = scale * diag(1,1,1,1,1, w,w,w,w,w), the ankle's pair times its torque
authority, as in the working setting), judged by the issue's criteria.

One line per (Tc, scale, w), one cell per experiment:
  F<t>   fell at t s
  PASS   walked, on E0's orbit (each of the last two impacts' Poincare errors within 1e-2
         of one of E0's last three, as tests/rhc_closed_loop_test.cc has it; E0 itself:
         always) and the speed of the last 2 s within 5 % of 0.5 m/s
  ok     walked, but not PASS
followed by the last Poincare error (pe), the speed (v) and the RHC's most Gauss-Newton
iterations in one solve (it).

  tools/rhc_sweep.py                       # the README's horizon x scale grid (w = 1e-3, §4's)
  tools/rhc_sweep.py --horizons=0.03 --scales=3e3,1e4,3e4,1e5 \
      --qd_weights=1e-3,1e-2,3e-2,1e-1     # the README's scale x q-dot weight grid

Needs build/tools/simulate (tools/build.sh).  Outputs go to a temporary directory.
"""
import argparse
import concurrent.futures
import itertools
import json
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
EXPERIMENTS = {"E0": [], "E1": ["--impulse_ns=40"],
               "E2": ["--impulse_ns=40", "--torso_mass_scale=1.5"], "E3": ["--start=rest"]}


def flag_error(flag, why):
    print(f"rhc_sweep: --{flag}: {why}", file=sys.stderr)
    sys.exit(2)


def positive_list(flag, text):
    try:
        values = [float(x) for x in text.split(",")]
    except ValueError:
        flag_error(flag, f"'{text}' is not a comma-separated list of numbers")
    if any(not (0 < v < float("inf")) for v in values):
        flag_error(flag, "every value must be a finite number > 0")
    return values


def on_orbit(e0, run):
    """Each of run's last two impacts within 1e-2 of one of E0's last three."""
    reference = e0["poincare_error"][-3:]
    last = run["poincare_error"][-2:]
    return len(reference) == 3 and len(last) == 2 and all(
        min(abs(pe - ref) for ref in reference) <= 1e-2 for pe in last)


def run(simulate, gait, work, tc, scale, w, experiment):
    out = os.path.join(work, f"{tc:g}_{scale:g}_{w:g}_{experiment}.json")
    weights = ",".join(["1"] * 5 + [f"{w:g}"] * 5)
    cmd = [simulate, "--controller=rhc", "--contact=pinned", "--duration_s=6", f"--gait={gait}",
           f"--rhc_horizon_s={tc:g}", f"--rhc_endpoint_scale={scale:g}",
           f"--rhc_endpoint_weights={weights}", f"--summary_json={out}"] + EXPERIMENTS[experiment]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)}: exit {done.returncode}: {done.stderr.strip()}")
    with open(out) as f:
        return json.load(f)


def cell(summary, e0):
    if summary["fell"]:
        return f"F{summary['fall_time']:.2f}"
    pe = summary["poincare_error"][-1]
    speed = summary["mean_speed_last_2s"]
    passed = not e0["fell"] and on_orbit(e0, summary) and abs(speed - 0.5) <= 0.025
    return (f"{'PASS' if passed else 'ok'} pe {pe:.3f} v {speed:.3f} "
            f"it {summary['rhc_max_iterations']}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--horizons", default="0.01,0.02,0.025,0.03,0.035,0.04",
                        help="Tc values, s (comma-separated)")
    parser.add_argument("--scales", default="5e3,1e4,2e4,4e4",
                        help="endpoint scales (comma-separated)")
    parser.add_argument("--qd_weights", default="1e-3",
                        help="q-dot weights w of Sf (comma-separated; §4: 1e-3)")
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1,
                        help="simulations at a time")
    parser.add_argument("--build_dir", default=os.path.join(ROOT, "build"))
    args = parser.parse_args()
    horizons = positive_list("horizons", args.horizons)
    scales = positive_list("scales", args.scales)
    qd_weights = positive_list("qd_weights", args.qd_weights)
    if args.jobs < 1:
        flag_error("jobs", "must be >= 1")
    simulate = os.path.join(args.build_dir, "tools", "simulate")
    if not os.access(simulate, os.X_OK):
        print(f"rhc_sweep: {simulate} missing: run tools/build.sh", file=sys.stderr)
        sys.exit(2)
    gait = os.path.join(ROOT, "data", "gait_vd0.5_landing5mm.csv")

    with tempfile.TemporaryDirectory() as work, \
            concurrent.futures.ThreadPoolExecutor(args.jobs) as pool:
        futures = {key: pool.submit(run, simulate, gait, work, *key)
                   for key in itertools.product(horizons, scales, qd_weights, EXPERIMENTS)}
        print(f"{'Tc':<6} {'scale':<6} {'w':<6} " +
              " | ".join(f"{e:<26}" for e in EXPERIMENTS))
        for tc, scale, w in itertools.product(horizons, scales, qd_weights):
            try:
                results = {e: futures[(tc, scale, w, e)].result() for e in EXPERIMENTS}
            except RuntimeError as error:
                print(f"rhc_sweep: {error}", file=sys.stderr)
                sys.exit(1)
            print(f"{tc:<6g} {scale:<6g} {w:<6g} " +
                  " | ".join(f"{cell(results[e], results['E0']):<26}" for e in EXPERIMENTS),
                  flush=True)


if __name__ == "__main__":
    main()
