#!/usr/bin/python3
"""The paper's §4.4 runs: 6 s from the gait, with a hip impulse or a torso
mass/inertia error, one simulate run each; prints a Markdown table.

  /usr/bin/python3 tools/pd_experiments.py --simulate=build/tools/simulate \\
      --gait=data/gait_vd0.5.csv -- --controller=pd

Arguments after "--" go to every run (e.g. --pd_feedforward=true,
--control_period_s=0.001, --contact=pinned, --friction_mu=inf).
"""

import argparse
import json
import subprocess
import sys

CASES = [("no push", {}),
         ("17 N*s", {"impulse_ns": 17}),
         ("18 N*s", {"impulse_ns": 18}),
         ("40 N*s", {"impulse_ns": 40}),
         ("torso x1.2", {"torso_mass_scale": 1.2}),
         ("torso x1.25", {"torso_mass_scale": 1.25}),
         ("torso x1.5", {"torso_mass_scale": 1.5})]


def run(simulate, gait, extra, flags):
    args = [simulate, "--gait=" + gait] + list(extra)
    args += ["--%s=%r" % (k, v) for k, v in flags.items()]
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        sys.exit("pd_experiments: %s failed (%d): %s" % (" ".join(args), done.returncode,
                                                          done.stderr.strip()))
    return json.loads(done.stdout)


def cell(value, digits):
    return "-" if value is None else ("%.*f" % (digits, value))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--simulate", default="build/tools/simulate")
    parser.add_argument("--gait", default="data/gait_vd0.5.csv")
    parser.add_argument("extra", nargs="*", help="flags for every simulate run")
    a = parser.parse_args()
    print("simulate flags: %s" % " ".join(a.extra))
    print()
    print("| case | fell | reason | at (s) | steps | sum u'u dt | speed last 2 s (m/s) "
          "| max f1h/f1v push | min f1v push (N) | Poincare err. first, last |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, flags in CASES:
        s = run(a.simulate, a.gait, a.extra, flags)
        pe = s["poincare_error"]
        pe_text = "-" if not pe else "%.3f, %.3f" % (pe[0], pe[-1])
        print("| %s | %s | %s | %s | %d | %s | %s | %s | %s | %s |" % (
            name, "yes" if s["fell"] else "no", s["fall_reason"] or "-",
            cell(s["fall_time"], 3), s["steps"], cell(s["sum_sq_torque"], 1),
            cell(s["mean_speed_last_2s"], 3), cell(s["max_friction_ratio_push"], 2),
            cell(s["min_f1v_push"], 0), pe_text))


if __name__ == "__main__":
    main()
