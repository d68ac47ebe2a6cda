#!/usr/bin/python3
"""Robustness limits of a controller by bisection (the paper's §4.4).

The largest hip impulse (N*s, at --impulse_time_s) and the largest torso
mass/inertia scale that the controller survives for the whole run (6 s from
the gait by default), each found by a coarse scan followed by bisection:

  * the scan runs the grid lo, lo + step, ... and stops at the first fall;
  * bisection then narrows [last survived, first fall] to --tolerance.

A survival after a fall on the scan grid is reported ("non-monotonic"):
bisection then describes only the first boundary.

  /usr/bin/python3 tools/pd_limits.py --simulate=build/tools/simulate \\
      --gait=data/gait_vd0.5.csv -- --controller=pd

Arguments after "--" go to every simulate run.  Prints one JSON object.
"""

import argparse
import json
import subprocess
import sys


def run(simulate, gait, extra, **flags):
    args = [simulate, "--gait=" + gait] + list(extra)
    args += ["--%s=%r" % (k, v) for k, v in flags.items()]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit("pd_limits: %s failed (%d): %s" % (" ".join(args), done.returncode,
                                                       done.stderr.strip()))
    return json.loads(done.stdout)


def brief(summary):
    keys = ("fell", "fall_reason", "fall_time", "steps", "sum_sq_torque",
            "mean_speed_last_2s", "max_friction_ratio_push", "min_f1v_push")
    return {k: summary.get(k) for k in keys}


def limit(survives, lo, hi, step, tolerance):
    """Largest value in [lo, hi] that survives, by scan and bisection."""
    grid, value = [], lo
    while value <= hi + 1e-12:
        grid.append(round(value, 10))
        value += step
    scanned = [(v, survives(v)) for v in grid]
    falls = [v for v, ok in scanned if not ok]
    if not falls:
        return {"limit": None, "note": "survived the whole range", "scan": scanned}
    first_fall = falls[0]
    survived = [v for v, ok in scanned if ok and v < first_fall]
    if not survived:
        return {"limit": None, "note": "fell at the low end", "scan": scanned}
    good, bad = survived[-1], first_fall
    while bad - good > tolerance:
        middle = 0.5 * (good + bad)
        if survives(middle):
            good = middle
        else:
            bad = middle
    later = [v for v, ok in scanned if ok and v > first_fall]
    return {"limit": good, "first_fall": bad,
            "non_monotonic_survivals": later, "scan": scanned}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--simulate", default="build/tools/simulate")
    parser.add_argument("--gait", default="data/gait_vd0.5.csv")
    parser.add_argument("--max_impulse_ns", type=float, default=60.0)
    parser.add_argument("--impulse_step_ns", type=float, default=2.0)
    parser.add_argument("--impulse_tolerance_ns", type=float, default=0.05)
    parser.add_argument("--max_torso_scale", type=float, default=2.0)
    parser.add_argument("--torso_scale_step", type=float, default=0.05)
    parser.add_argument("--torso_scale_tolerance", type=float, default=0.001)
    parser.add_argument("extra", nargs="*", help="flags for every simulate run")
    a = parser.parse_args()

    def survives(**flags):
        return not run(a.simulate, a.gait, a.extra, **flags)["fell"]

    impulse = limit(lambda v: survives(impulse_ns=v), 0.0, a.max_impulse_ns,
                    a.impulse_step_ns, a.impulse_tolerance_ns)
    torso = limit(lambda v: survives(torso_mass_scale=v), 1.0, a.max_torso_scale,
                  a.torso_scale_step, a.torso_scale_tolerance)
    result = {"simulate_flags": a.extra, "gait": a.gait,
              "impulse_ns": impulse, "torso_mass_scale": torso}
    for name, found in (("impulse_ns", impulse), ("torso_mass_scale", torso)):
        for key in ("limit", "first_fall"):
            if found.get(key) is not None:
                found[key + "_run"] = brief(run(a.simulate, a.gait, a.extra,
                                                **{name: found[key]}))
    json.dump(result, sys.stdout, indent=1)
    print()


if __name__ == "__main__":
    main()
