#!/usr/bin/python3
"""The speed command experiment: simulate --gait_library --speed_command with
the commanded speed stepped 0.5 -> 0.8 -> 0.4 m/s (at 4 s and 8 s, 12 s
runs), for each controller setting and contact, without a push and with a
40 N*s push at each change; writes one JSON document (docs/conventions.md §8,
"The speed command experiment").

  /usr/bin/python3 tools/experiments/speed_command.py [--gait_library=data/gait_library]
      [--build_dir=build] [--controllers=rhc,rhc-stiff,rhc-tc10,pd] [--contacts=pinned,unilateral]
      [--speed_command=0:0.5,4:0.8,8:0.4] [--duration_s=12] [--push_ns=40]
      [--jobs=N | --scheduler=tcp://host:port] [--runs_dir=DIR] [--out=speed_command.json]

What is measured, per run and per piece of the command (from t_c, speed v):
  window means  the hip's mean horizontal speed over [t_c, t_c + 2 s) and
                [t_c + 2 s, t_c + 4 s) (world hip_x of the time series,
                interpolated at the window's ends; a window past the run's end
                or its fall is null);
  step speeds   each step's mean speed, (hip_x at its impact - hip_x at the
                previous impact) / its duration, for the steps that end in
                the piece (a step that straddles t_c counts);
  reach time    the first impact t_k > t_c from which every step ending in
                the piece is within +-5 % of v: t_k - t_c (so at least the
                length of the first step after the change: the measure is
                one step late by construction); null if never (or if a fall
                ends the piece before it);
  within 3 s    reach time <= 3 s.
and the fall (reason, time) and the RHC's solve times (median, p99, max, µs;
summary solve_us).  Beside them, "constant": each setting (pinned foot)
started on the gait of each commanded speed with that speed held, its mean
speed over the last 2 s (summary mean_speed_last_2s): the speed the setting
walks at on that gait, change or no change.  A bad flag or a missing/malformed
library index: one line naming it, exit 2; a tool failure: one line naming the run, exit 1.
"""
import bisect
import json
import math
import os
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from biped_experiments import cli, files, library, protocol  # noqa: E402
from biped_experiments.runner import (ExperimentError, SimulationRunner,  # noqa: E402
                                      add_backend_flags, backend_from_flags, run_command,
                                      tool_path)

COMMAND = "0:0.5,4:0.8,8:0.4"
DURATION_S = 12.0
PUSH_NS = protocol.PUSH_NS       # §4.1's 40 N*s, 0.01 s at the hip
TOLERANCE = 0.05                 # +-5 % of the command
WINDOW_S = 2.0
REACH_LIMIT_S = 3.0
CONTROLLERS = ("rhc", "rhc-stiff", "rhc-tc10", "pd")
SWITCHES = ("impact", "immediate")   # simulate --speed_command_switch


class LibraryRunner(SimulationRunner):
    """simulate with --gait_library and --speed_command instead of --gait."""

    def __init__(self, simulate, library, command, runs_dir, backend):
        super().__init__(simulate, None, runs_dir, backend, base_flags={})
        self.library, self.speed_command = library, command

    def command(self, name, flags):
        args = super().command(name, flags)
        return [args[0], f"--gait_library={self.library}",
                f"--speed_command={self.speed_command}"] + args[2:]


def parse_command(text):
    """[(t, v), ...] of a --speed_command, or flag_error."""
    pieces = []
    for piece in text.split(","):
        t, sep, v = piece.partition(":")
        try:
            t, v = float(t), float(v)
        except ValueError:
            sep = ""
        if not sep or not (math.isfinite(t) and math.isfinite(v) and v > 0):
            cli.flag_error("speed_command", f"'{piece}' is not t:v with finite t and v > 0")
        if (not pieces and t != 0) or (pieces and t <= pieces[-1][0]):
            cli.flag_error("speed_command", "times must start at 0 and increase strictly")
        pieces.append((t, v))
    return pieces


def interp(ts, xs, t):
    """xs at t, linear in the time series (t within its range)."""
    k = bisect.bisect_left(ts, t)
    if k <= 0:
        return xs[0]
    if k >= len(ts):
        return xs[-1]
    if ts[k] == ts[k - 1]:
        return xs[k]
    s = (t - ts[k - 1]) / (ts[k] - ts[k - 1])
    return xs[k - 1] + s * (xs[k] - xs[k - 1])


def measure(summary, columns, command, duration_s):
    """The run's pieces (see the module's doc) and its fall."""
    ts, xs = columns["t"], columns["hip_x"]
    end = summary["fall_time"] if summary["fell"] else duration_s
    impacts = [t for t in summary["impact_times"] if t <= end]
    steps = []  # (start, end, mean speed)
    for k, t in enumerate(impacts):
        start = impacts[k - 1] if k > 0 else 0.0
        steps.append((start, t, (interp(ts, xs, t) - interp(ts, xs, start)) / (t - start)))
    pieces = []
    for i, (t_c, v) in enumerate(command):
        t_next = command[i + 1][0] if i + 1 < len(command) else duration_s
        windows = []
        for w in range(2):
            a, b = t_c + w * WINDOW_S, t_c + (w + 1) * WINDOW_S
            windows.append(None if b > end + 1e-9 else
                           (interp(ts, xs, b) - interp(ts, xs, a)) / (b - a))
        in_piece = [s for s in steps if t_c < s[1] <= t_next]
        reach = None
        for k in range(len(in_piece)):
            if all(abs(s[2] - v) <= TOLERANCE * v for s in in_piece[k:]):
                reach = in_piece[k][1] - t_c
                break
        if summary["fell"] and summary["fall_time"] < t_next:
            reach = None
        pieces.append({
            "t_s": t_c, "v_mps": v, "window_means_mps": windows,
            "step_speeds_mps": [s[2] for s in in_piece],
            "step_end_times_s": [s[1] for s in in_piece],
            "reach_time_s": reach,
            "within_limit": reach is not None and reach <= REACH_LIMIT_S,
        })
    return pieces


def main():
    parser = cli.FlagParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gait_library", default="data/gait_library")
    parser.add_argument("--build_dir", default="build")
    parser.add_argument("--controllers", default=",".join(CONTROLLERS),
                        help="protocol.CONTROLLERS labels, comma-separated")
    parser.add_argument("--contacts", default=",".join(protocol.CONTACTS))
    parser.add_argument("--speed_command", default=COMMAND)
    parser.add_argument("--duration_s", type=float, default=DURATION_S)
    parser.add_argument("--push_ns", type=float, default=PUSH_NS)
    parser.add_argument("--switches", default=",".join(SWITCHES),
                        help="simulate --speed_command_switch values to run, comma-separated")
    parser.add_argument("--runs_dir", default="",
                        help="where the runs' CSV and JSON go (empty: a temporary folder)")
    parser.add_argument("--out", default="speed_command.json")
    add_backend_flags(parser)
    a = parser.parse_args()
    command = parse_command(a.speed_command)
    if not 0 < a.duration_s <= 1e5:
        cli.flag_error("duration_s", "must be in (0, 1e5]")
    if not 0 <= a.push_ns < float("inf"):
        cli.flag_error("push_ns", "must be a finite number >= 0")
    out_dir = os.path.dirname(os.path.abspath(a.out))
    if not os.path.isdir(out_dir) or os.path.isdir(a.out):
        cli.flag_error("out", f"'{a.out}' is not a file in an existing folder")
    controllers = a.controllers.split(",")
    for label in controllers:
        if label not in protocol.CONTROLLERS:
            cli.flag_error("controllers", f"unknown setting '{label}' (valid: "
                           f"{', '.join(protocol.CONTROLLERS)})")
    switches = a.switches.split(",")
    for switch in switches:
        if switch not in SWITCHES:
            cli.flag_error("switches", f"unknown value '{switch}' (valid: {', '.join(SWITCHES)})")
    contacts = a.contacts.split(",")
    for contact in contacts:
        if contact not in protocol.CONTACTS:
            cli.flag_error("contacts", f"unknown contact '{contact}'")
    try:
        speeds = [row["vd_mps"] for row in library.read_index(a.gait_library)]
        simulate = os.path.abspath(tool_path(a.build_dir, "simulate"))
    except (files.InputError, ExperimentError) as e:
        files.fail(e)
    lo, hi = min(speeds), max(speeds)
    for t, v in command:
        if not lo <= v <= hi:
            cli.flag_error("speed_command", f"speed {v:g} at t={t:g} outside the library's "
                           f"[{lo:g}, {hi:g}] m/s ({index_path})")

    # The push at each change (the instant the command steps), or none.
    pushes = [None] + ([t for t, _ in command[1:]] if a.push_ns > 0 else [])
    planned = {}
    for switch in switches:
        for label in controllers:
            for contact in contacts:
                for push in pushes:
                    flags = dict(protocol.CONTROLLERS[label].flags)
                    flags.update({"contact": contact, "duration_s": a.duration_s,
                                  "speed_command_switch": switch})
                    if push is not None:
                        flags.update({"impulse_ns": a.push_ns, "impulse_time_s": push})
                    name = (f"{label}_{contact}_{switch}_" +
                            ("nopush" if push is None else f"push{push:g}"))
                    planned[name] = (label, contact, switch, push, flags)
    # Each setting on each commanded speed's gait, the speed held.
    constant = {}
    for label in controllers:
        for v in sorted({v for _, v in command}):
            flags = dict(protocol.CONTROLLERS[label].flags)
            flags.update({"contact": "pinned", "duration_s": a.duration_s})
            constant[f"{label}_constant{v:g}"] = (label, v, flags)
    started = time.time()
    with tempfile.TemporaryDirectory() as scratch:
        runs_dir = os.path.abspath(a.runs_dir or scratch)  # the workers' paths are absolute
        library_dir = os.path.abspath(a.gait_library)
        os.makedirs(runs_dir, exist_ok=True)
        try:
            with backend_from_flags(a) as backend:
                runner = LibraryRunner(simulate, library_dir, a.speed_command, runs_dir, backend)
                # One map over the backend for every run.
                commands = {name: runner.command(name, p[-1]) for name, p in planned.items()}
                for name, (label, v, flags) in constant.items():
                    held = LibraryRunner(simulate, library_dir, f"0:{v!r}", runs_dir, backend)
                    commands[name] = held.command(name, flags)
                done = backend.map(run_command, list(commands.values()))
                summaries = {name: SimulationRunner._summary(name, commands[name], *result)
                             for name, result in zip(commands, done)}
            runs = {}
            for name, (label, contact, switch, push, flags) in planned.items():
                s = summaries[name]
                _, columns = files.read_table(os.path.join(runs_dir, name + ".csv"),
                                              ["t", "hip_x"])
                runs[name] = {
                    "controller": label, "contact": contact, "switch": switch,
                    "switch_times_s": s["speed_command_switch_times"], "push_time_s": push,
                    "push_ns": a.push_ns if push is not None else 0.0,
                    "fell": s["fell"], "fall_reason": s["fall_reason"],
                    "fall_time_s": s["fall_time"], "steps": s["steps"],
                    "solve_us": s["solve_us"],
                    "pieces": measure(s, columns, command, a.duration_s),
                }
            constant_runs = {
                name: {"controller": label, "v_mps": v, "contact": "pinned",
                       "fell": summaries[name]["fell"],
                       "fall_reason": summaries[name]["fall_reason"],
                       "fall_time_s": summaries[name]["fall_time"],
                       "mean_speed_last_2s": summaries[name]["mean_speed_last_2s"]}
                for name, (label, v, _) in constant.items()}
        except ExperimentError as e:
            print(f"speed_command: {e}", file=sys.stderr)
            sys.exit(1)
        except files.InputError as e:
            files.fail(e)
    doc = {
        "gait_library": a.gait_library,
        "library_speeds_mps": [lo, hi],
        "speed_command": [[t, v] for t, v in command],
        "duration_s": a.duration_s, "push_ns": a.push_ns, "controllers": controllers,
        "contacts": contacts, "switches": switches,
        "tolerance": TOLERANCE, "window_s": WINDOW_S, "reach_limit_s": REACH_LIMIT_S,
        "runs": runs, "constant": constant_runs,
        "simulate_runs": len(planned) + len(constant),
        "elapsed_s": time.time() - started,
    }
    files.write_text_atomically(a.out, json.dumps(doc, indent=1) + "\n")
    print(f"speed_command: {len(planned)} runs in {doc['elapsed_s']:.1f} s, wrote {a.out}",
          file=sys.stderr)


if __name__ == "__main__":
    main()
