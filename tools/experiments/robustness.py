#!/usr/bin/python3
"""The robustness analysis of controller settings (biped_experiments/robustness.py
says what each part computes): push map over the phases of one step in both
directions, torso mass/inertia range, a basin slice from rest, and the stride
map's Floquet multipliers; writes one JSON document (docs/conventions.md §8,
"The robustness analysis") and the push-map figure.

  /usr/bin/python3 tools/experiments/robustness.py [--controllers=pd,rhc,...]
      [--phases=20] [--resolution_ns=0.5] [--jobs=N | --scheduler=tcp://host:port]
      [--out=robustness.json] [--figure=robustness.png] [-- SIMULATE FLAGS]

With simulate flags after "--" the analysis is of that one setting
(--label names it); without, of the protocol's settings --controllers names
(protocol.CONTROLLERS).  The runs are tasks on Dask: a LocalCluster of --jobs
workers, or the cluster whose scheduler --scheduler names (every worker needs
the simulate binary and the gait at the same paths).  A bad flag, an
unreachable scheduler, a missing simulate or gait: one line naming it, exit 2;
a tool failure: one line naming the run, exit 1.
"""
import json
import os
import subprocess
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from biped_experiments import cli, files, protocol, robustness  # noqa: E402
from biped_experiments.runner import (ExperimentError, add_backend_flags,  # noqa: E402
                                      backend_from_flags, flag_args)


class ProgressBar:
    """A one-line progress bar on stderr (tasks done of all)."""

    def __init__(self, total, width=30, stream=None):
        self.total, self.done, self.width = total, 0, width
        self.stream = stream or sys.stderr
        self.draw()

    def draw(self):
        filled = self.width * self.done // max(1, self.total)
        self.stream.write(f"\rrobustness: [{'#' * filled}{'.' * (self.width - filled)}] "
                          f"{self.done}/{self.total} tasks")
        if self.done >= self.total:
            self.stream.write("\n")
        self.stream.flush()

    def __call__(self, count):
        self.done += count
        self.draw()


def parse_basin(text):
    try:
        lean, rate = (int(v) for v in text.split("x"))
    except ValueError:
        cli.flag_error("basin", f"'{text}' is not LEANSxRATES (e.g. 5x5)")
    if lean < 1 or rate < 1:
        cli.flag_error("basin", "both counts must be >= 1")
    return lean, rate


def grid_from_flags(a):
    cli.at_least_one("phases", a.phases)
    for flag, value, lo in (("push_max_ns", a.push_max_ns, 0.0),
                            ("push_step_ns", a.push_step_ns, 0.0),
                            ("push_fine_max_ns", a.push_fine_max_ns, 0.0),
                            ("push_fine_step_ns", a.push_fine_step_ns, 0.0),
                            ("resolution_ns", a.resolution_ns, 0.0),
                            ("torso_step", a.torso_step, 0.0),
                            ("torso_resolution", a.torso_resolution, 0.0),
                            ("fd_step", a.fd_step, 0.0), ("duration_s", a.duration_s, 0.0)):
        if not (value > lo and value < float("inf")):
            cli.flag_error(flag, f"must be a finite number > {lo:g}")
    if a.push_step_ns > a.push_max_ns:
        cli.flag_error("push_step_ns", "must be <= --push_max_ns")
    if a.push_fine_max_ns > a.push_max_ns:
        cli.flag_error("push_fine_max_ns", "must be <= --push_max_ns")
    if a.push_fine_step_ns > a.push_fine_max_ns:
        cli.flag_error("push_fine_step_ns", "must be <= --push_fine_max_ns")
    if a.resolution_ns >= a.push_fine_step_ns:
        cli.flag_error("resolution_ns", "must be < --push_fine_step_ns")
    if a.torso_resolution >= a.torso_step:
        cli.flag_error("torso_resolution", "must be < --torso_step")
    if not 0 < a.torso_step <= 0.9:
        cli.flag_error("torso_step", "must be in (0, 0.9]")
    if a.fd_step > 1e-2:
        cli.flag_error("fd_step", "must be <= 1e-2")
    if a.contact not in protocol.CONTACTS:
        cli.flag_error("contact", f"unknown contact '{a.contact}' (valid: "
                       f"{', '.join(protocol.CONTACTS)})")
    lean, rate = parse_basin(a.basin)
    parts = tuple(p for p in a.parts.split(",") if p)
    unknown = [p for p in parts if p not in robustness.PARTS]
    if unknown or not parts:
        cli.flag_error("parts", f"unknown part '{','.join(unknown)}' (valid: "
                       f"{', '.join(robustness.PARTS)})")
    return robustness.Grid(phases=a.phases, push_max_ns=a.push_max_ns,
                           push_step_ns=a.push_step_ns, push_fine_max_ns=a.push_fine_max_ns,
                           push_fine_step_ns=a.push_fine_step_ns, resolution_ns=a.resolution_ns,
                           torso_step=a.torso_step, torso_resolution=a.torso_resolution,
                           basin_lean=lean, basin_rate=rate, fd_step=a.fd_step,
                           duration_s=a.duration_s, contact=a.contact, parts=parts)


def settings_from_flags(a):
    if a.extra:
        return [robustness.Setting(a.label, flags_of(a.extra), "simulate flags")]
    labels = [x for x in a.controllers.split(",") if x]
    unknown = [x for x in labels if x not in protocol.CONTROLLERS]
    if unknown or not labels:
        cli.flag_error("controllers", f"unknown setting '{','.join(unknown)}' (valid: "
                       f"{', '.join(protocol.CONTROLLERS)})")
    return [s for s in robustness.protocol_settings() if s.label in labels]


def flags_of(extra):
    """{flag: value} of '--key=value' simulate flags."""
    flags = {}
    for arg in extra:
        if not arg.startswith("--") or "=" not in arg:
            cli.flag_error("", f"simulate flag '{arg}' is not --name=value")
        key, _, value = arg[2:].partition("=")
        flags[key] = value
    return flags


def check_simulate(simulate, gait, settings, grid):
    """Every setting's flags as simulate reads them (a 1 ms run), so that a bad
    one is named before the cluster starts; exit 2 with simulate's line."""
    for s in settings:
        args = ([simulate, f"--gait={gait}", "--duration_s=0.001", f"--contact={grid.contact}"]
                + flag_args(s.flags))
        done = subprocess.run(args, capture_output=True, text=True)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
            print(f"robustness.py: setting {s.label}: {last}", file=sys.stderr)
            sys.exit(cli.EXIT_USAGE)


def check_output(flag, path):
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        cli.flag_error(flag, f"cannot write '{path}': folder '{folder}' does not exist")
    if os.path.isdir(path):
        cli.flag_error(flag, f"'{path}' is a directory")


def main():
    parser = cli.FlagParser(description=__doc__.split("\n")[0])
    add_backend_flags(parser)
    parser.add_argument("--build_dir", default="build", help="where tools/simulate is")
    parser.add_argument("--simulate", default="", help="the simulate binary (default: "
                        "--build_dir's tools/simulate)")
    parser.add_argument("--gait", default=protocol.WALKING_GAIT)
    parser.add_argument("--controllers", default=",".join(protocol.CONTROLLERS),
                        help="protocol settings to analyse (without simulate flags after --)")
    parser.add_argument("--label", default="flags", help="the name of the setting after --")
    parser.add_argument("--phases", type=int, default=robustness.Grid.phases)
    parser.add_argument("--push_max_ns", type=float, default=robustness.Grid.push_max_ns)
    parser.add_argument("--push_step_ns", type=float, default=robustness.Grid.push_step_ns)
    parser.add_argument("--push_fine_max_ns", type=float,
                        default=robustness.Grid.push_fine_max_ns,
                        help="the push scan steps by --push_fine_step_ns up to here")
    parser.add_argument("--push_fine_step_ns", type=float,
                        default=robustness.Grid.push_fine_step_ns)
    parser.add_argument("--resolution_ns", type=float, default=robustness.Grid.resolution_ns)
    parser.add_argument("--torso_step", type=float, default=robustness.Grid.torso_step)
    parser.add_argument("--torso_resolution", type=float,
                        default=robustness.Grid.torso_resolution)
    parser.add_argument("--basin", default="5x5", help="basin grid: leans x ankle rates")
    parser.add_argument("--fd_step", type=float, default=robustness.Grid.fd_step,
                        help="the Floquet Jacobian's state step")
    parser.add_argument("--duration_s", type=float, default=robustness.Grid.duration_s)
    parser.add_argument("--contact", default=robustness.Grid.contact)
    parser.add_argument("--parts", default=",".join(robustness.PARTS),
                        help=f"which parts to compute ({', '.join(robustness.PARTS)})")
    parser.add_argument("--out", default="robustness.json")
    parser.add_argument("--figure", default="", help="the push-map figure (PNG); empty: none")
    parser.add_argument("extra", nargs="*", help="simulate flags of one setting")
    a = parser.parse_args()
    cli.at_least_one("jobs", a.jobs)
    grid = grid_from_flags(a)
    settings = settings_from_flags(a)
    simulate = a.simulate or os.path.join(a.build_dir, "tools", "simulate")
    if not os.access(simulate, os.X_OK) or os.path.isdir(simulate):
        cli.flag_error("simulate" if a.simulate else "build_dir",
                       f"{simulate}: no simulate binary (run tools/scripts/build.sh)")
    try:
        files.read_gait(a.gait)
    except files.InputError as e:
        files.fail(e)
    check_output("out", a.out)
    if a.figure:
        check_output("figure", a.figure)
    check_simulate(simulate, a.gait, settings, grid)
    simulate, gait = os.path.abspath(simulate), os.path.abspath(a.gait)
    backend = backend_from_flags(a)
    try:
        info = {"scheduler": a.scheduler or "LocalCluster", "workers": backend.workers()}
        version = files.source_version(os.path.dirname(os.path.abspath(__file__)))
        doc = robustness.run_analysis(backend, simulate, gait, settings, grid, version, info,
                                      progress=ProgressBar)
    except ExperimentError as e:
        print(f"robustness.py: {e}", file=sys.stderr)
        sys.exit(1)
    finally:
        backend.close()
    files.write_text_atomically(a.out, json.dumps(doc, indent=1) + "\n")
    if a.figure:
        robustness.draw_push_map(doc, a.figure)
    print(f"robustness.py: {doc['simulate_runs']} simulations in {doc['elapsed_s']:.1f} s; "
          f"wrote {a.out}" + (f" and {a.figure}" if a.figure else ""), file=sys.stderr)


if __name__ == "__main__":
    main()
