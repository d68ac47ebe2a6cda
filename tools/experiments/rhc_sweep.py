#!/usr/bin/python3
"""The RHC's E0-E3 (pinned foot, the experiments' gait, the protocol's
duration) over a grid of horizons Tc (h = 1, control still every 10 ms),
endpoint scales and q-dot weights (Sf = scale * diag(1,1,1,1,1, w,w,w,w,w), the
ankle's pair times its torque authority, as in the working setting), judged by
the issue's criteria.

One line per (Tc, scale, w), one cell per experiment:
  F<t>   fell at t s
  PASS   walked, on E0's orbit (biped_experiments.protocol.on_e0_orbit:
         tests/rhc_closed_loop_test.cc's rule; E0 itself always is) and the
         speed of the last 2 s within 5 % of the gait's vd
  ok     walked, but not PASS
followed by the last Poincare error (pe), the speed (v) and the RHC's most Gauss-Newton
iterations in one solve (it).

  /usr/bin/python3 tools/experiments/rhc_sweep.py   # the README's horizon x scale grid (w = 1e-3)
  /usr/bin/python3 tools/experiments/rhc_sweep.py --horizons=0.03 --scales=3e3,1e4,3e4,1e5 \\
      --qd_weights=1e-3,1e-2,3e-2,1e-1              # the README's scale x q-dot weight grid

Needs build/tools/simulate (tools/scripts/build.sh).  Outputs go to a
temporary directory.  A bad flag: one line naming it, exit 2.
"""
import concurrent.futures
import itertools
import os
import sys
import tempfile

from biped_experiments import cli, files, protocol
from biped_experiments.runner import (DaskMap, ExperimentError, SimulationRunner,
                                      tool_path)

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CONTACT = "pinned"


def sweep_flags(tc, scale, w, experiment):
    """simulate flags of one experiment at one grid point."""
    weights = ",".join(["1"] * 5 + [f"{w:g}"] * 5)
    return dict(protocol.CONTROLLERS[protocol.PAPER_RHC].flags, contact=CONTACT,
                rhc_horizon_s=tc, rhc_endpoint_scale=scale, rhc_endpoint_weights=weights,
                **protocol.EXPERIMENTS[experiment])


def run_point(runner, tc, scale, w):
    """E0-E3 at one grid point: {experiment: summary}."""
    return runner.run_many({e: sweep_flags(tc, scale, w, e) for e in protocol.EXPERIMENTS})


def cell(summary, e0, vd):
    if summary["fell"]:
        return f"F{summary['fall_time']:.2f}"
    pe = summary["poincare_error"][-1]
    speed = summary["mean_speed_last_2s"]
    passed = not e0["fell"] and protocol.on_e0_orbit(
        e0["poincare_error"], summary["poincare_error"]) and protocol.at_gait_speed(speed, vd)
    return (f"{'PASS' if passed else 'ok'} pe {pe:.3f} v {speed:.3f} "
            f"it {summary['rhc_max_iterations']}")


def main():
    parser = cli.FlagParser(description=__doc__.split("\n\n")[0])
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
    horizons = cli.positive_list("horizons", args.horizons)
    scales = cli.positive_list("scales", args.scales)
    qd_weights = cli.positive_list("qd_weights", args.qd_weights)
    cli.at_least_one("jobs", args.jobs)
    gait = os.path.join(ROOT, protocol.WALKING_GAIT)
    try:
        simulate = os.path.abspath(tool_path(args.build_dir, "simulate"))
        vd = float(files.read_gait(gait)[0]["vd"])
    except (ExperimentError, files.InputError) as error:
        print(f"rhc_sweep: {error}", file=sys.stderr)
        sys.exit(2)

    points = list(itertools.product(horizons, scales, qd_weights))
    with tempfile.TemporaryDirectory() as work, DaskMap(args.jobs) as backend, \
            concurrent.futures.ThreadPoolExecutor(len(points)) as pool:
        runner = SimulationRunner(simulate, gait, work, backend, write_csv=False)
        futures = [pool.submit(run_point, runner, *point) for point in points]
        print(f"{'Tc':<6} {'scale':<6} {'w':<6} " +
              " | ".join(f"{e:<26}" for e in protocol.EXPERIMENTS))
        for (tc, scale, w), future in zip(points, futures):
            try:
                results = future.result()
            except ExperimentError as error:
                print(f"rhc_sweep: {error}", file=sys.stderr)
                sys.exit(1)
            print(f"{tc:<6g} {scale:<6g} {w:<6g} " +
                  " | ".join(f"{cell(results[e], results['E0'], vd):<26}"
                             for e in protocol.EXPERIMENTS), flush=True)


if __name__ == "__main__":
    main()
