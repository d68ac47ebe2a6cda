#!/usr/bin/python3
"""The experiments of the paper's §4, the one way to run them.

  reproduce  the whole protocol of the reproduction report (report/REPORT.md):
             optimizes the two gaits, runs E0-E4, the PD cases and the
             robustness limits, writes every run's CSV and JSON under
             --runs_dir and the results table report/results.json.
  cases      the PD comparison cases of §4.4 (0, 17, 18, 40 N*s, torso x1.2,
             x1.25, x1.5) with the flags after "--"; prints a Markdown table.
  limits     the largest survivable impulse and torso scale (coarse scan,
             then bisection) with the flags after "--"; prints JSON.

  /usr/bin/python3 tools/experiments.py reproduce
  /usr/bin/python3 tools/experiments.py cases -- --controller=pd --contact=pinned
  /usr/bin/python3 tools/experiments.py limits -- --controller=rhc --contact=pinned

Independent runs go in parallel (--jobs simulate processes at a time).  A
fall is a result (simulate exits 0 and says "fell"); any other failure of a
tool stops everything with one line naming the run.
"""

import argparse
import concurrent.futures
import dataclasses
import json
import os
import subprocess
import sys
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "plotting"))
import biped_plot  # noqa: E402

# --- The protocol (the report's; keep REPORT.md's wording in make_report.py) --

DURATION_S = 6.0                 # every run: 6 s (§4.4's cost window)
PUSH_TIME_S = 2.21               # §4.1: the push starts at 2.21 s ...
PUSH_NS = 40.0                   # ... 4000 N at the hip for 0.01 s
TORSO_ERROR_SCALE = 1.5          # §4.2: +50 % torso mass and inertia
PD_COMPARISON_PUSH_NS = 17.0     # §4.4: the cost comparison at 17 N*s ...
PD_COMPARISON_TORSO_SCALE = 1.2  # ... and with +20 % torso
LANDING_CLEARANCE_M = 0.005      # the walkable gait (README: the literal one grazes)
CONTACTS = ("pinned", "unilateral")  # pinned: the paper's model; unilateral: mu = 1

# E0-E3 (§4.1-4.3): simulate flags of each, all from the gait unless stated.
EXPERIMENTS = {
    "E0": {},
    "E1": {"impulse_ns": PUSH_NS},
    "E2": {"impulse_ns": PUSH_NS, "torso_mass_scale": TORSO_ERROR_SCALE},
    "E3": {"start": "rest"},
}
# Controllers by label: simulate flags.
CONTROLLERS = {
    "rhc": {"controller": "rhc"},                                # the working setting
    "rhc-tc10": {"controller": "rhc", "rhc_horizon_s": 0.01},    # working Sf, §4's Tc
    "rhc-paper": {"controller": "rhc", "rhc_setting": "paper"},  # §4's Tc and Sf
    "pd": {"controller": "pd"},                             # §4.4, feedforward, 10 ms
}
EXPERIMENT_CONTROLLERS = ("rhc", "rhc-tc10", "rhc-paper")
# §4.4's PD runs (and the RHC at the two cost-comparison points).
PD_CASES = [("impulse_ns", 0.0), ("impulse_ns", PD_COMPARISON_PUSH_NS), ("impulse_ns", 18.0),
            ("impulse_ns", PUSH_NS), ("torso_mass_scale", PD_COMPARISON_TORSO_SCALE),
            ("torso_mass_scale", 1.25), ("torso_mass_scale", TORSO_ERROR_SCALE)]
COST_COMPARISON = [("impulse_ns", PD_COMPARISON_PUSH_NS),
                   ("torso_mass_scale", PD_COMPARISON_TORSO_SCALE)]
LIMIT_CONTROLLERS = ("rhc", "pd")
# A diagnostic beside the protocol: E1 (pinned) with the joint-box fall check
# practically off, to tell whether E1's fall is the project's joint criterion
# (a knee bent 20 degrees backwards) or the robot's.
JOINT_CHECK_OFF_MARGIN_RAD = 10.0
DIAGNOSTIC_RUNS = {
    "rhc_E1-joint-check-off_pinned": (
        "rhc", "E1-joint-check-off", "pinned",
        dict(CONTROLLERS["rhc"], contact="pinned",
             joint_limit_margin_rad=JOINT_CHECK_OFF_MARGIN_RAD, **EXPERIMENTS["E1"])),
}


@dataclasses.dataclass(frozen=True)
class SearchRange:
    """A robustness search: a scan lo, lo + step, ..., hi, then bisection of
    each bracket [survived, fell] down to tolerance."""
    lo: float
    hi: float
    step: float
    tolerance: float

    def grid(self):
        count = int(round((self.hi - self.lo) / self.step))
        return [round(self.lo + k * self.step, 10) for k in range(count + 1)]


LIMIT_RANGES = {
    "impulse_ns": SearchRange(lo=0.0, hi=60.0, step=5.0, tolerance=0.5),
    "torso_mass_scale": SearchRange(lo=1.0, hi=2.0, step=0.05, tolerance=0.01),
}
CASE_PREFIX = {"impulse_ns": "impulse", "torso_mass_scale": "torso"}

# The summary fields results.json keeps of every experiment run.
SUMMARY_FIELDS = ("controller", "start", "fell", "fall_reason", "fall_time", "fall_detail",
                  "steps", "duration", "sum_sq_torque", "mean_speed_last_2s", "max_abs_xcop",
                  "poincare_error", "solve_us", "impact_times", "step_lengths",
                  "max_friction_ratio", "max_friction_ratio_push", "min_f1v", "min_f1v_push",
                  "pull_time", "final_hip_x", "options")
# ... and of every scan and bisection run.
BRIEF_FIELDS = ("fell", "fall_reason", "fall_time", "steps", "sum_sq_torque")


class ExperimentError(Exception):
    """A tool failed (not a fall): the message names the run."""


def format_value(value):
    """A flag value as simulate reads it back exactly."""
    return repr(float(value)) if isinstance(value, float) else str(value)


def case_name(quantity, value):
    return f"{CASE_PREFIX[quantity]}{value:g}"


def run_name(controller, case, contact):
    return f"{controller}_{case}_{contact}"


class Simulator:
    """Runs simulate on one gait, at most `jobs` processes at a time (any
    number of threads may call run)."""

    def __init__(self, simulate, gait, runs_dir, jobs, extra_flags=(), write_csv=True):
        self.simulate = simulate
        self.gait = gait
        self.runs_dir = runs_dir
        self.extra_flags = list(extra_flags)
        self.write_csv = write_csv
        self._slots = threading.Semaphore(jobs)
        self._lock = threading.Lock()
        self.count = 0

    def run(self, name, flags):
        """Runs one simulation; returns its summary (dict)."""
        args = [self.simulate, f"--gait={self.gait}", f"--duration_s={DURATION_S!r}",
                f"--impulse_time_s={PUSH_TIME_S!r}"] + self.extra_flags
        args += [f"--{key}={format_value(value)}" for key, value in flags.items()]
        summary_path = None
        if self.runs_dir:
            summary_path = os.path.join(self.runs_dir, name + ".json")
            args.append(f"--summary_json={summary_path}")
            if self.write_csv:
                args.append(f"--out_csv={os.path.join(self.runs_dir, name + '.csv')}")
        with self._slots:
            done = subprocess.run(args, capture_output=True, text=True)
        with self._lock:
            self.count += 1
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["(no message)"])[-1]
            raise ExperimentError(f"run {name}: {' '.join(args)}: exit {done.returncode}: {last}")
        try:
            return json.loads(done.stdout)
        except ValueError as e:
            raise ExperimentError(f"run {name}: simulate's summary is not JSON: {e}")


def pick(summary, fields):
    return {key: summary.get(key) for key in fields}


# --- Robustness limits --------------------------------------------------------

def bisect(survives, good, bad, tolerance):
    """Narrows [good (survived), bad (fell)] to tolerance; returns
    (good, bad, {value: brief} of the runs made)."""
    runs = {}
    while abs(bad - good) > tolerance:
        middle = 0.5 * (good + bad)
        survived, brief = survives(middle)
        runs[middle] = brief
        if survived:
            good = middle
        else:
            bad = middle
    return good, bad, runs


def find_limit(survives, search, parallel_map):
    """The largest value the controller survives, from `search.lo` up.

    survives(value) -> (bool, brief).  The scan runs the whole grid (through
    parallel_map) so that a survival above a fall shows up: the result's
    "limit" is the boundary below the first fall (every scanned value up to it
    survived), "non_monotonic_survivals" the scanned values that survived
    above a fall, and "largest_survived" the boundary above the largest
    surviving scan value (equal to "limit" when survival is monotonic)."""
    grid = search.grid()
    scan = list(zip(grid, parallel_map(survives, grid)))
    result = {"range": dataclasses.asdict(search),
              "scan": [dict(value=v, **brief) for v, (_, brief) in scan]}
    survived = [v for v, (ok, _) in scan if ok]
    fell = [v for v, (ok, _) in scan if not ok]
    result["non_monotonic_survivals"] = [v for v in survived if fell and v > fell[0]]
    if not fell:
        result.update(limit=None, first_fall=None, largest_survived=None,
                      note=f"survived the whole range (up to {search.hi:g})")
        return result
    if fell[0] == grid[0]:
        result.update(limit=None, first_fall=fell[0], largest_survived=None,
                      note=f"fell at the low end ({search.lo:g})")
        result["first_fall_run"] = dict(scan)[fell[0]][1]
        return result
    below_first_fall = max(v for v in survived if v < fell[0])
    brackets = [(below_first_fall, fell[0])]
    top = max(survived)
    above_top = [v for v in fell if v > top]
    if result["non_monotonic_survivals"] and above_top:
        brackets.append((top, min(above_top)))
    bisections = parallel_map(lambda b: bisect(survives, b[0], b[1], search.tolerance), brackets)
    briefs = {v: brief for v, (_, brief) in scan}
    for _, _, runs in bisections:
        briefs.update(runs)
    limit, first_fall, _ = bisections[0]
    result.update(limit=limit, first_fall=first_fall,
                  limit_run=briefs[limit], first_fall_run=briefs[first_fall],
                  bisection=[dict(value=v, **b) for v, b in sorted(briefs.items())
                             if v not in grid])
    if len(bisections) > 1:
        result["largest_survived"] = bisections[1][0]
        result["largest_survived_first_fall"] = bisections[1][1]
    elif result["non_monotonic_survivals"]:
        result["largest_survived"] = top  # it survived the end of the range
    else:
        result["largest_survived"] = limit
    return result


def thread_map(function, items):
    """Runs function over items in threads (the Simulator throttles the
    processes); returns the results in order."""
    items = list(items)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, len(items))) as pool:
        return list(pool.map(function, items))


def limit_series(simulator, controller, contact, quantity, base_flags=None):
    """find_limit for one controller, contact and quantity."""
    flags = dict(base_flags if base_flags is not None else CONTROLLERS[controller])
    if contact:
        flags["contact"] = contact

    def survives(value):
        name = run_name(f"limit-{controller}", case_name(quantity, value), contact or "flags")
        summary = simulator.run(name, dict(flags, **{quantity: value}))
        return not summary["fell"], pick(summary, BRIEF_FIELDS)

    result = find_limit(survives, LIMIT_RANGES[quantity], thread_map)
    result.update(controller=controller, contact=contact, quantity=quantity)
    return result


# --- The whole protocol ---------------------------------------------------------

def machine():
    model = "unknown"
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "load_average_1min": os.getloadavg()[0]}


def source_version(root):
    """git describe of the sources the runs were made with ('unknown' outside
    a git checkout)."""
    try:
        done = subprocess.run(["git", "-C", root, "describe", "--always", "--dirty"],
                              capture_output=True, text=True)
    except OSError:  # no git on the machine
        return "unknown"
    return done.stdout.strip() if done.returncode == 0 else "unknown"


def gait_difference(path, committed):
    """Largest |difference| over every column and node between two gait files."""
    _, a = biped_plot.read_table(path, biped_plot.GAIT_COLUMNS)
    _, b = biped_plot.read_table(committed, biped_plot.GAIT_COLUMNS)
    if len(a["t"]) != len(b["t"]):
        return None
    return max(abs(x - y) for c in biped_plot.GAIT_COLUMNS for x, y in zip(a[c], b[c]))


def optimize_gaits(optimize_gait, flagfile, gait_dir, log_dir, committed_dir):
    """Regenerates the paper's literal gait and the landing-clearance gait in
    parallel; returns {label: {"file", "flags", "header", "log", "committed"}},
    "committed" comparing it with the file of the same name in committed_dir."""
    outputs = {
        "literal": ("gait_vd0.5.csv", []),
        "landing": ("gait_vd0.5_landing5mm.csv",
                    [f"--landing_clearance_m={LANDING_CLEARANCE_M!r}"]),
    }

    def optimize(label):
        file_name, extra = outputs[label]
        path = os.path.join(gait_dir, file_name)
        args = [optimize_gait, f"--flagfile={flagfile}", f"--out={path}"] + extra
        done = subprocess.run(args, capture_output=True, text=True)
        log = os.path.join(log_dir, f"optimize_gait_{label}.log")
        biped_plot.write_text_atomically(log, done.stdout + done.stderr)
        if done.returncode != 0:
            raise ExperimentError(f"gait {label}: {' '.join(args)}: exit {done.returncode} "
                                  f"(log: {log})")
        header, _ = biped_plot.read_table(path, biped_plot.GAIT_COLUMNS)
        entry = {"file": path, "flags": [f"--flagfile={flagfile}"] + extra,
                 "header": header, "log": log}
        committed = os.path.join(committed_dir, file_name)
        if os.path.isfile(committed):
            entry["committed"] = {"file": committed,
                                  "max_abs_difference": gait_difference(path, committed)}
        return entry

    labels = list(outputs)
    return dict(zip(labels, thread_map(optimize, labels)))


def experiment_runs():
    """Every fixed run of the protocol: {name: (controller, case, contact, flags)}."""
    runs = {}
    for contact in CONTACTS:
        for controller in EXPERIMENT_CONTROLLERS:
            for case, flags in EXPERIMENTS.items():
                runs[run_name(controller, case, contact)] = (
                    controller, case, contact, dict(CONTROLLERS[controller], contact=contact,
                                                    **flags))
        for quantity, value in PD_CASES:
            runs[run_name("pd", case_name(quantity, value), contact)] = (
                "pd", case_name(quantity, value), contact,
                dict(CONTROLLERS["pd"], contact=contact, **{quantity: value}))
        for quantity, value in COST_COMPARISON:
            runs[run_name("rhc", case_name(quantity, value), contact)] = (
                "rhc", case_name(quantity, value), contact,
                dict(CONTROLLERS["rhc"], contact=contact, **{quantity: value}))
    runs.update(DIAGNOSTIC_RUNS)
    return runs


def cost_comparison_at_pd_limits(runs, limits):
    """Where the PD falls at §4.4's 17 N*s or torso x1.2, the RHC-vs-PD cost
    comparison is repeated at the largest value the PD survives (its limit)."""
    extra = {}
    for contact in CONTACTS:
        for quantity, value in COST_COMPARISON:
            pd_run = runs[run_name("pd", case_name(quantity, value), contact)]
            pd_limit = limits[(("pd", contact, quantity))]["limit"]
            if not pd_run["summary"]["fell"] or pd_limit is None:
                continue
            for controller in ("rhc", "pd"):
                name = run_name(controller, case_name(quantity, pd_limit), contact)
                extra[name] = (controller, case_name(quantity, pd_limit), contact,
                               dict(CONTROLLERS[controller], contact=contact,
                                    **{quantity: pd_limit}))
    return extra


def execute_runs(simulator, planned):
    """Runs planned {name: (controller, case, contact, flags)} in parallel."""
    names = list(planned)
    summaries = thread_map(lambda n: simulator.run(n, planned[n][3]), names)
    return {name: {"controller": planned[name][0], "case": planned[name][1],
                   "contact": planned[name][2], "flags": planned[name][3],
                   "summary": pick(summary, SUMMARY_FIELDS)}
            for name, summary in zip(names, summaries)}


def protocol():
    return {
        "duration_s": DURATION_S, "push_time_s": PUSH_TIME_S, "push_ns": PUSH_NS,
        "torso_error_scale": TORSO_ERROR_SCALE,
        "pd_comparison_push_ns": PD_COMPARISON_PUSH_NS,
        "pd_comparison_torso_scale": PD_COMPARISON_TORSO_SCALE,
        "landing_clearance_m": LANDING_CLEARANCE_M, "contacts": list(CONTACTS),
        "experiments": EXPERIMENTS, "controllers": CONTROLLERS,
        "experiment_controllers": list(EXPERIMENT_CONTROLLERS),
        "pd_cases": [[q, v] for q, v in PD_CASES],
        "cost_comparison": [[q, v] for q, v in COST_COMPARISON],
        "limit_controllers": list(LIMIT_CONTROLLERS),
        "diagnostic_runs": list(DIAGNOSTIC_RUNS),
        "limit_ranges": {q: dataclasses.asdict(r) for q, r in LIMIT_RANGES.items()},
    }


def reproduce(a):
    started = time.monotonic()
    version = source_version(os.path.dirname(os.path.abspath(__file__)))  # before any output
    host = machine()  # its load average before our runs
    runs_dir = os.path.join(a.out_dir, "runs")
    log_dir = os.path.join(a.out_dir, "logs")
    gait_dir = os.path.join(a.report_dir, "gaits")
    for folder in (runs_dir, log_dir, gait_dir):
        os.makedirs(folder, exist_ok=True)
    tools = os.path.join(a.build_dir, "tools")
    simulate, optimize_gait = (os.path.join(tools, n) for n in ("simulate", "optimize_gait"))
    for tool in (simulate, optimize_gait):
        if not os.access(tool, os.X_OK):
            raise ExperimentError(f"{tool}: not built (run tools/build.sh)")

    progress("optimizing the literal and the landing-clearance gait")
    gaits = optimize_gaits(optimize_gait, a.gait_flags, gait_dir, log_dir,
                           os.path.dirname(a.gait_flags))
    gaits_s = time.monotonic() - started
    progress(f"gaits: T = {float(gaits['literal']['header']['T']):.4f} s and "
             f"{float(gaits['landing']['header']['T']):.4f} s ({gaits_s:.1f} s)")

    simulator = Simulator(simulate, gaits["landing"]["file"], runs_dir, a.jobs)
    planned = experiment_runs()
    series = [(c, contact, q) for c in LIMIT_CONTROLLERS for contact in CONTACTS
              for q in LIMIT_RANGES]
    progress(f"{len(planned)} experiment runs and {len(series)} limit searches "
             f"on {a.jobs} cores")
    with concurrent.futures.ThreadPoolExecutor(max_workers=len(series) + 1) as pool:
        runs_future = pool.submit(execute_runs, simulator, planned)
        limit_futures = {key: pool.submit(limit_series, simulator, *key) for key in series}
        runs = runs_future.result()
        progress(f"experiment runs done ({simulator.count} runs so far)")
        limits = {key: f.result() for key, f in limit_futures.items()}
    progress(f"limit searches done ({simulator.count} runs so far)")
    runs.update(execute_runs(simulator, cost_comparison_at_pd_limits(runs, limits)))
    runs_s = time.monotonic() - started - gaits_s
    progress(f"{simulator.count} simulations in {runs_s:.1f} s")

    results = {
        "generated_by": "tools/experiments.py reproduce",
        "source_version": version,
        "machine": host, "protocol": protocol(), "gaits": gaits,
        "simulate_runs": simulator.count, "runs_dir": runs_dir,
        "timing_s": {"gaits": gaits_s, "simulations": runs_s},
        "runs": runs, "limits": list(limits.values()),
    }
    out = os.path.join(a.report_dir, "results.json")
    biped_plot.write_text_atomically(out, json.dumps(results, indent=1) + "\n")
    progress(f"wrote {out}")


# --- Ad hoc subcommands ----------------------------------------------------------

def cell(value, digits):
    return "-" if value is None else f"{value:.{digits}f}"


def cases(a):
    simulator = Simulator(a.simulate, a.gait, None, a.jobs, a.extra)
    names = [case_name(q, v) for q, v in PD_CASES]
    summaries = thread_map(lambda qv: simulator.run(case_name(*qv), {qv[0]: qv[1]}), PD_CASES)
    print(f"simulate flags: {' '.join(a.extra)}\n")
    print("| case | fell | reason | at (s) | steps | sum u'u dt | speed last 2 s (m/s) "
          "| max f1h/f1v push | min f1v push (N) | Poincare err. first, last |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, s in zip(names, summaries):
        pe = s["poincare_error"]
        pe_text = "-" if not pe else f"{pe[0]:.3f}, {pe[-1]:.3f}"
        print(f"| {name} | {'yes' if s['fell'] else 'no'} | {s['fall_reason'] or '-'} "
              f"| {cell(s['fall_time'], 3)} | {s['steps']} | {cell(s['sum_sq_torque'], 1)} "
              f"| {cell(s['mean_speed_last_2s'], 3)} "
              f"| {cell(s['max_friction_ratio_push'], 2)} | {cell(s['min_f1v_push'], 0)} "
              f"| {pe_text} |")


def limits(a):
    simulator = Simulator(a.simulate, a.gait, None, a.jobs, a.extra)
    found = thread_map(lambda q: limit_series(simulator, "flags", None, q, base_flags={}),
                       list(LIMIT_RANGES))
    json.dump({"simulate_flags": a.extra, "gait": a.gait, "limits": found}, sys.stdout,
              indent=1)
    print()


def progress(message):
    print(f"experiments: {message}", file=sys.stderr, flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--jobs", type=int, default=os.cpu_count(),
                        help="simulate processes at a time")
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("reproduce", help="the report's whole protocol")
    run.add_argument("--build_dir", default="build")
    run.add_argument("--gait_flags", default="data/paper_gait.flags",
                     help="optimize_gait flagfile of the paper's gait")
    run.add_argument("--out_dir", default="build/reproduction",
                     help="every run's CSV and JSON (runs/), the tools' logs (logs/)")
    run.add_argument("--report_dir", default="report",
                     help="results.json and the regenerated gaits (gaits/)")
    for name in ("cases", "limits"):
        sub = commands.add_parser(name, help=f"the {name} with the flags after --")
        sub.add_argument("--simulate", default="build/tools/simulate")
        sub.add_argument("--gait", default="data/gait_vd0.5_landing5mm.csv")
        sub.add_argument("extra", nargs="*", help="flags for every simulate run")
    a = parser.parse_args()
    if a.jobs < 1:
        parser.error("--jobs must be >= 1")
    try:
        {"reproduce": reproduce, "cases": cases, "limits": limits}[a.command](a)
    except (ExperimentError, biped_plot.InputError) as e:
        print(f"experiments: {e}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
