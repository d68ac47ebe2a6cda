#!/usr/bin/python3
"""The PD servo's reading of §4.4 (issue 16): for every reading of what §4.4
leaves open (biped_experiments/pd_readings.py: rate 10 ms, 1 ms or
continuous; ankle limit 50, 500 or none; feedforward on or off; reference by
time or hip-x phase), the largest impulse and torso scale the PD survives on
the pinned foot (coarse scan, then bisection: biped_experiments/limits.py)
and its ∫uᵀu at the paper's points (17 N·s, torso ×1.2); each reading scored
against the paper's limits, the best one measured again with the other
reading of the reference past T, and the default `pd`'s settings recognized
among the readings.  Writes one JSON document (docs/conventions.md §8,
"The PD study") that make_report.py renders.

  /usr/bin/python3 tools/experiments/pd_study.py [--jobs=N | --scheduler=tcp://host:port]
      [--build_dir=build]
      [--results=report/results.json | --gait=FILE] [--out=report/pd_study.json]

Runs go through biped_experiments.runner.SimulationRunner on Dask (DaskMap:
a LocalCluster of --jobs workers or --scheduler's cluster).
A bad flag: one line naming it, exit 2; a tool failure: one line naming the
run, exit 1.
"""
import concurrent.futures
import dataclasses
import json
import os
import sys
import threading
import time

from biped_experiments import cli, files, pd_readings, protocol
from biped_experiments.limits import BRIEF_FIELDS, find_limit
from biped_experiments.results import Node
from biped_experiments.runner import (ExperimentError, SimulationRunner, add_backend_flags,
                                      backend_from_flags, thread_map, tool_path)

# A disturbance at these values is none: the runs are the undisturbed one.
UNDISTURBED = {"impulse_ns": 0.0, "torso_mass_scale": 1.0}


class Runs:
    """The study's simulations, each made once.  Every process costs ~25 ms
    of CPU before it simulates anything, so the study avoids repeating one:

      * the same flags (the undisturbed run starts both scans of a reading)
        run once;
      * a reading whose torque limits are looser than the next tighter
        reading's (pd_readings.DIMENSIONS orders them) takes that reading's
        run wherever it saturated nothing (pd_saturated_calls = 0): the clip
        never acted, so the two runs are the same to the last bit."""

    def __init__(self, runner):
        self.runner = runner
        self.made = 0
        self._done = {}
        self._lock = threading.Lock()

    def _once(self, name, flags):
        key = json.dumps(flags, sort_keys=True)
        with self._lock:
            future = self._done.get(key)
            owner = future is None
            if owner:
                future = self._done[key] = concurrent.futures.Future()
        if owner:
            try:
                future.set_result(self.runner.run(name, flags))
                with self._lock:
                    self.made += 1
            except Exception as e:  # every waiter sees the failure
                future.set_exception(e)
        return future.result()

    def run(self, name, flags, quantity, value):
        """(summary, own) of a reading's run (flags) disturbed by quantity =
        value; own: made with these flags, not taken from a tighter reading."""
        disturbed = dict(flags) if UNDISTURBED[quantity] == value else \
            dict(flags, **{quantity: value})
        tighter = pd_readings.tighter_limits(flags)
        if tighter is not None:
            summary, _ = self.run(name, tighter, quantity, value)
            if summary["pd_saturated_calls"] == 0:
                return summary, False
        return self._once(name, disturbed), True


def search_limits(runs, reading):
    """find_limit of every quantity for one reading: {quantity: result}.  A
    reading that falls undisturbed is not pushed: its searches are its
    undisturbed run alone (a limit of none)."""
    def survives(quantity, value):
        name = protocol.run_name(f"pd-reading{reading['index']}",
                                 protocol.case_name(quantity, value), pd_readings.CONTACT)
        summary, own = runs.run(name, reading["flags"], quantity, value)
        if own:
            reading.setdefault("settings", pd_readings.settings(summary))
        return not summary["fell"], {key: summary.get(key) for key in BRIEF_FIELDS}

    walks, _ = survives("impulse_ns", UNDISTURBED["impulse_ns"])

    def series(quantity):
        search = pd_readings.SEARCHES[quantity]
        if not walks:
            search = dataclasses.replace(search, hi=search.lo)
        return find_limit(lambda value: survives(quantity, value), search, thread_map)

    quantities = list(pd_readings.SEARCHES)
    return dict(zip(quantities, thread_map(series, quantities)))


def at_target(limit, quantity):
    """The scan's run at the paper's point (the grid has it), or None for a
    reading that falls undisturbed."""
    target = pd_readings.TARGETS[quantity]
    for run in limit["scan"]:
        if run["value"] == target:
            return run
    if limit["scan"][0]["fell"]:
        return None
    raise AssertionError(f"{quantity}: the scan {pd_readings.SEARCHES[quantity]} misses {target}")


def recorded_settings(runs, name, flags):
    """The settings a run of these flags records (a short undisturbed run)."""
    return pd_readings.settings(runs.runner.run(name, dict(flags, duration_s=SETTINGS_RUN_S)))


# The length of the runs that only record settings, s.
SETTINGS_RUN_S = 0.01


def measure(runs, index, flags):
    """A reading's entry of the study."""
    reading = {"index": index, "flags": flags}
    limits = search_limits(runs, reading)
    if "settings" not in reading:  # every run taken from a tighter reading's
        reading["settings"] = recorded_settings(runs, f"pd-reading{index}_settings", flags)
    reading.update(limits=limits,
                   at_targets={q: at_target(limits[q], q) for q in pd_readings.TARGETS},
                   score=pd_readings.score(limits))
    return reading


def progress(message):
    print(f"pd_study: {message}", file=sys.stderr, flush=True)


def study(runner):
    started = time.monotonic()
    runs = Runs(runner)
    readings = pd_readings.readings()
    progress(f"{len(readings)} readings, two limit searches each")
    entries = thread_map(lambda k: measure(runs, k, readings[k]), range(len(readings)))
    scored = [e for e in entries if e["score"] is not None]
    best = min(scored, key=lambda e: e["score"]) if scored else None
    variant = None
    if best is not None:
        variant = measure(runs, len(readings),
                          dict(best["flags"], **pd_readings.PAST_END_VARIANT))
        variant["variant_of"] = best["index"]
    default_flags = dict(protocol.CONTROLLERS[protocol.PAPER_PD].flags,
                         contact=pd_readings.CONTACT)
    default = recorded_settings(runs, f"{protocol.PAPER_PD}_settings", default_flags)
    matches = [e["index"] for e in entries if e["settings"] == default]
    return {
        "generated_by": "tools/experiments/pd_study.py",
        "gait": runner.gait, "contact": pd_readings.CONTACT,
        "run_flags": runner.base_flags,
        "dimensions": [name for name, _ in pd_readings.DIMENSIONS],
        "searches": {q: vars(s) for q, s in pd_readings.SEARCHES.items()},
        "targets": pd_readings.TARGETS, "within": pd_readings.WITHIN,
        "scoring": pd_readings.SCORING,
        "readings": entries,
        "best": None if best is None else best["index"],
        "past_end_variant": variant,
        "default_pd": {"label": protocol.PAPER_PD, "settings": default,
                       "reading": matches[0] if matches else None},
        "simulations": runs.made, "simulate_runs": runner.count,
        "elapsed_s": time.monotonic() - started,
    }


def closed_loop_gait(results_path):
    """The gait results.json's closed-loop runs used."""
    results = Node.read(results_path)
    label = results["closed_loop_gait"].string()
    return results["gaits"][label]["file"].string()


def main():
    parser = cli.FlagParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build_dir", default="build", help="where tools/simulate is")
    parser.add_argument("--results", default="report/results.json",
                        help="the reproduction's results: the study runs on its closed-loop gait")
    parser.add_argument("--gait", default="", help="the gait to run on instead of --results'")
    parser.add_argument("--out", default="report/pd_study.json")
    add_backend_flags(parser)
    a = parser.parse_args()
    cli.at_least_one("jobs", a.jobs)
    try:
        gait = os.path.abspath(a.gait or closed_loop_gait(a.results))
        files.read_gait(gait)
        simulate = os.path.abspath(tool_path(a.build_dir, "simulate"))
        with backend_from_flags(a) as backend:
            result = study(SimulationRunner(simulate, gait, None, backend))
    except files.InputError as e:
        files.fail(e)
    except ExperimentError as e:
        print(f"pd_study: {e}", file=sys.stderr)
        sys.exit(1)
    files.write_text_atomically(a.out, json.dumps(result, indent=1) + "\n")
    progress(f"{result['simulate_runs']} simulations in {result['elapsed_s']:.1f} s; wrote {a.out}")


if __name__ == "__main__":
    main()
