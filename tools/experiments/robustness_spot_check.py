#!/usr/bin/python3
"""An independent spot check of a robustness analysis' push map
(tools/experiments/robustness.py's JSON): single simulate runs, made here
with subprocess and the flags the JSON records (not through the analysis'
runner or search), at `--phases` phases of each setting's map (first, middle,
last by default) in both directions: at limit - resolution the robot must
survive and at limit + resolution it must fall (a limit past the scan's top:
it must survive the top).  Prints one line per check and a verdict; exit 1
when a run disagrees with the map.

  /usr/bin/python3 tools/experiments/robustness_spot_check.py --robustness=robustness.json
      [--simulate=build/tools/simulate] [--phases=3]
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from biped_experiments import cli, files  # noqa: E402
from biped_experiments.runner import flag_args  # noqa: E402

SIGN = {"forward": 1.0, "backward": -1.0}


def run(simulate, gait, flags):
    args = [simulate, f"--gait={gait}"] + flag_args(flags)
    done = subprocess.run(args, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"robustness_spot_check: {' '.join(args)}: exit {done.returncode}: "
                         f"{done.stderr.strip()}")
    return json.loads(done.stdout)


def picked(count, phases):
    if phases <= count:
        return list(range(phases))
    return sorted({round(k * (phases - 1) / (count - 1)) for k in range(count)}) \
        if count > 1 else [0]


def main():
    parser = cli.FlagParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robustness", required=True)
    parser.add_argument("--simulate", default="build/tools/simulate")
    parser.add_argument("--phases", type=int, default=3)
    a = parser.parse_args()
    cli.at_least_one("phases", a.phases)
    try:
        doc = files.read_json(a.robustness)
    except files.InputError as e:
        files.fail(e)
    if not os.access(a.simulate, os.X_OK):
        cli.flag_error("simulate", f"{a.simulate}: no simulate binary")
    grid, gait = doc["grid"], doc["gait"]
    resolution = doc["push_range"]["tolerance"]
    top = doc["push_range"]["hi"]
    checks = disagreements = 0
    for label, entry in doc["results"].items():
        if "push_map" not in entry or "forward" not in entry["push_map"][0]:
            print(f"{label}: no push map ({entry.get('note', 'not computed')})")
            continue
        base = dict(entry["flags"], contact=grid["contact"], duration_s=grid["duration_s"])
        for k in picked(a.phases, len(entry["push_map"])):
            point = entry["push_map"][k]
            for direction, sign in SIGN.items():
                limit = point[direction]
                if limit["limit"] is None and limit.get("first_fall") is None:
                    trials = [(top, True)]                      # survived the whole scan
                elif limit["limit"] is None:
                    trials = [(limit["first_fall"], False)]     # fell at the low end
                else:
                    trials = [(max(0.0, limit["limit"] - resolution), True),
                              (limit["limit"] + resolution, False)]
                for value, expect_survive in trials:
                    summary = run(a.simulate, gait, dict(base, impulse_time_s=point["time_s"],
                                                         impulse_ns=sign * value))
                    survived = not summary["fell"]
                    ok = survived == expect_survive
                    checks += 1
                    disagreements += not ok
                    outcome = "survives" if survived else \
                        f"falls ({summary['fall_reason']} at {summary['fall_time']:.3f} s)"
                    print(f"{label:10s} phase {point['phase']:.2f} {direction:8s} "
                          f"map limit {limit['limit']!s:>7} -> {sign * value:+8.2f} N*s: "
                          f"{outcome:42s} {'agrees' if ok else 'DISAGREES'}")
    print(f"robustness_spot_check: {checks} runs, {disagreements} disagree with the map "
          f"(resolution {resolution:g} N*s)")
    sys.exit(1 if disagreements else 0)


if __name__ == "__main__":
    main()
