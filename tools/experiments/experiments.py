#!/usr/bin/python3
"""The experiments of the paper's §4, the one way to run them (the protocol
itself is biped_experiments/protocol.py).

  reproduce  the whole protocol of the reproduction report (report/REPORT.md):
             optimizes the two gaits, runs E0-E4, the PD cases and the
             robustness limits, writes every run's CSV and JSON under
             --out_dir/runs and the results table report/results.json.
  cases      the PD comparison cases of §4.4 (0, 17, 18, 40 N*s, torso x1.2,
             x1.25, x1.5) with the flags after "--"; prints a Markdown table.
  limits     the largest survivable impulse and torso scale (coarse scan,
             then bisection) with the flags after "--"; prints JSON.

  /usr/bin/python3 tools/experiments/experiments.py reproduce
  /usr/bin/python3 tools/experiments/experiments.py cases -- --controller=pd --contact=pinned
  /usr/bin/python3 tools/experiments/experiments.py limits -- --controller=rhc --contact=pinned

Every simulation is a task on Dask (biped_experiments/runner.py's DaskMap):
a LocalCluster of --jobs single-threaded workers, or the cluster whose
scheduler --scheduler names.  reproduce also runs the robustness analysis
(biped_experiments/robustness.py) on the report's settings with a coarse grid
(--robustness_* flags; tools/experiments/robustness.py for finer ones) and
writes --robustness_out.  A fall is a result (simulate exits 0 and says
"fell"); any other failure of a tool stops everything with one line naming
the run.
"""

import concurrent.futures
import json
import os
import re
import subprocess
import sys
import time

from biped_experiments import cli, files, protocol, robustness
from biped_experiments.limits import BRIEF_FIELDS, find_limit
from biped_experiments.runner import (ExperimentError, SimulationRunner, add_backend_flags,
                                      backend_from_flags, flag_args, thread_map, tool_path)

# The summary fields results.json keeps of every experiment run, besides the
# controller's own (prefixed by its name: rhc_..., pd_...; docs/conventions.md
# §8), which include the settings it ran with.
SUMMARY_FIELDS = ("controller", "start", "fell", "fall_reason", "fall_time", "fall_detail",
                  "steps", "duration", "sum_sq_torque", "mean_speed_last_2s", "max_abs_xcop",
                  "poincare_error", "solve_us", "impact_times", "step_lengths",
                  "max_friction_ratio", "max_friction_ratio_push", "min_f1v", "min_f1v_push",
                  "pull_time", "final_hip_x", "options")


def pick(summary, fields):
    return {key: summary.get(key) for key in fields}


def kept_summary(summary):
    """SUMMARY_FIELDS and the controller's own fields of a summary."""
    kept = pick(summary, SUMMARY_FIELDS)
    prefix = f"{summary.get('controller')}_"
    kept.update((key, value) for key, value in summary.items() if key.startswith(prefix))
    return kept


# --- Robustness limits --------------------------------------------------------

def limit_series(runner, controller, contact, quantity, base_flags=None):
    """find_limit for one controller, contact and quantity."""
    flags = dict(base_flags if base_flags is not None
                 else protocol.CONTROLLERS[controller].flags)
    if contact:
        flags["contact"] = contact

    def survives(value):
        summary = runner.run(protocol.limit_run_name(controller, quantity, value, contact),
                             dict(flags, **{quantity: value}))
        return not summary["fell"], pick(summary, BRIEF_FIELDS)

    result = find_limit(survives, protocol.LIMIT_RANGES[quantity], thread_map)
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


def gait_difference(path, committed):
    """Largest |difference| over every column and node between two gait files."""
    _, a = files.read_gait(path)
    _, b = files.read_gait(committed)
    if len(a["t"]) != len(b["t"]):
        return None
    return max(abs(x - y) for c in files.GAIT_COLUMNS for x, y in zip(a[c], b[c]))


def optimize_gaits(optimize_gait, data_dir, gait_dir, log_dir):
    """Regenerates protocol.GAITS (the paper's literal gait and the
    experiments' gait) from their flagfiles in data_dir, in parallel; returns
    {label: {"file", "flags", "header", "log", "committed"}}, "committed"
    comparing it with the file of the same name in data_dir."""
    committed_dir = data_dir

    def optimize(label):
        file_name, flagfile = protocol.GAITS[label]
        path = os.path.join(gait_dir, file_name)
        flags = [f"--flagfile={os.path.join(data_dir, flagfile)}"]
        args = [optimize_gait] + flags + [f"--out={path}"]
        done = subprocess.run(args, capture_output=True, text=True)
        log = os.path.join(log_dir, f"optimize_gait_{label}.log")
        files.write_text_atomically(log, done.stdout + done.stderr)
        if done.returncode != 0:
            raise ExperimentError(f"gait {label}: {' '.join(args)}: exit {done.returncode} "
                                  f"(log: {log})")
        header, _ = files.read_gait(path)
        entry = {"file": path, "flags": flags, "header": header, "log": log}
        committed = os.path.join(committed_dir, file_name)
        if os.path.isfile(committed):
            entry["committed"] = {"file": committed,
                                  "max_abs_difference": gait_difference(path, committed)}
        return entry

    labels = list(protocol.GAITS)
    return dict(zip(labels, thread_map(optimize, labels)))


GAIT_LIBRARY_DIR = "gait_library"  # in --data_dir (committed) and --report_dir


def build_gait_library(build_dir, data_dir, report_dir, log_dir):
    """Regenerates the gait library (tools/experiments/gait_library.py's
    defaults but the folder) into report_dir/gait_library and compares it
    file by file, byte for byte, with data_dir/gait_library; returns
    results.json's "gait_library" entry."""
    script = os.path.join(os.path.dirname(os.path.abspath(__file__)), "gait_library.py")
    out_dir = os.path.join(report_dir, GAIT_LIBRARY_DIR)
    flagfile = os.path.join(data_dir, protocol.GAITS[protocol.CLOSED_LOOP_GAIT][1])
    args = [sys.executable, script, f"--flagfile={os.path.abspath(flagfile)}",
            f"--out_dir={out_dir}", f"--build_dir={os.path.abspath(build_dir)}"]
    done = subprocess.run(args, capture_output=True, text=True)
    log = os.path.join(log_dir, "gait_library.log")
    files.write_text_atomically(log, done.stdout + done.stderr)
    if done.returncode != 0:
        raise ExperimentError(f"gait library: {' '.join(args)}: exit {done.returncode} "
                              f"(log: {log})")
    wall = re.search(r"^gait library: \d+ gaits in (\S+) s wall time", done.stdout, re.MULTILINE)
    start = re.search(r"from vd = (\S+)$", done.stdout, re.MULTILINE)
    if not wall or not start:
        raise ExperimentError(f"gait library: no wall time in its output (log: {log})")
    committed = os.path.join(data_dir, GAIT_LIBRARY_DIR)

    def contents(folder):
        if not os.path.isdir(folder):
            return {}
        found = {}
        for name in sorted(os.listdir(folder)):
            with open(os.path.join(folder, name), "rb") as f:
                found[name] = f.read()
        return found
    new, old = contents(out_dir), contents(committed)
    differing = sorted(n for n in set(new) | set(old) if new.get(n) != old.get(n))
    return {"dir": out_dir, "flagfile": flagfile,
            "start_vd": float(start.group(1)), "wall_time_s": float(wall.group(1)),
            "gaits": len(new) - 1, "log": log,
            "committed": {"dir": committed, "differing_files": differing}}


def execute_runs(runner, planned):
    """Runs planned {name: PlannedRun} in parallel; returns results.json's
    entries of them."""
    summaries = runner.run_many({name: run.flags for name, run in planned.items()})
    return {name: {"controller": run.controller, "case": run.case, "contact": run.contact,
                   "flags": run.flags, "summary": kept_summary(summaries[name])}
            for name, run in planned.items()}


# The main job's push scan: 0, 2.5, ..., 10 N*s, then every
# --robustness_push_step_ns up to 120.
ROBUSTNESS_FINE_STEP_NS = 2.5
ROBUSTNESS_FINE_MAX_NS = 10.0


def robustness_grid(a):
    """The reproduction's robustness grid (coarse: the main job's budget)."""
    for flag in ("robustness_phases", "robustness_push_step_ns", "robustness_resolution_ns"):
        if not 0 < getattr(a, flag) < float("inf"):
            cli.flag_error(flag, "must be a finite number > 0")
    if a.robustness_resolution_ns >= ROBUSTNESS_FINE_STEP_NS:
        cli.flag_error("robustness_resolution_ns", f"must be < {ROBUSTNESS_FINE_STEP_NS:g} "
                       "(the scan's fine step)")
    lean, rate = (a.robustness_basin, a.robustness_basin)
    if lean < 1:
        cli.flag_error("robustness_basin", "must be >= 1")
    return robustness.Grid(phases=a.robustness_phases, push_step_ns=a.robustness_push_step_ns,
                           push_fine_step_ns=ROBUSTNESS_FINE_STEP_NS,
                           push_fine_max_ns=ROBUSTNESS_FINE_MAX_NS,
                           resolution_ns=a.robustness_resolution_ns, torso_step=0.25,
                           torso_resolution=0.05, torso_max=2.5, basin_lean=lean,
                           basin_rate=rate)


def reproduce(a):
    started = time.monotonic()
    version = files.source_version(os.path.dirname(os.path.abspath(__file__)))  # before any output
    host = machine()  # its load average before our runs
    runs_dir = os.path.join(a.out_dir, "runs")
    log_dir = os.path.join(a.out_dir, "logs")
    gait_dir = os.path.join(a.report_dir, "gaits")
    for folder in (runs_dir, log_dir, gait_dir):
        os.makedirs(folder, exist_ok=True)
    a.robustness_out = a.robustness_out or os.path.join(a.report_dir, "robustness.json")
    if os.path.isdir(a.robustness_out) or not os.path.isdir(
            os.path.dirname(os.path.abspath(a.robustness_out))):
        cli.flag_error("robustness_out", f"cannot write '{a.robustness_out}': a directory, "
                       "or its folder does not exist")  # checked before any run
    simulate = os.path.abspath(tool_path(a.build_dir, "simulate"))
    optimize_gait = tool_path(a.build_dir, "optimize_gait")
    grid = robustness_grid(a)

    # The cluster starts (~2 s) while the gaits are optimized.
    with concurrent.futures.ThreadPoolExecutor(max_workers=1) as pool:
        backend_future = pool.submit(backend_from_flags, a)
        progress("optimizing the literal and the experiments' gait")
        gaits = optimize_gaits(optimize_gait, a.data_dir, gait_dir, log_dir)
        progress("the gait library")
        gait_library = build_gait_library(a.build_dir, a.data_dir, a.report_dir, log_dir)
        backend = backend_future.result()
    gaits_s = time.monotonic() - started
    progress(f"gaits: T = {float(gaits['literal']['header']['T']):.4f} s and "
             f"{float(gaits['landing']['header']['T']):.4f} s; the library of "
             f"{gait_library['gaits']} gaits in {gait_library['wall_time_s']:.2f} s, "
             + ("the committed one" if not gait_library["committed"]["differing_files"] else
                f"NOT the committed one ({', '.join(gait_library['committed']['differing_files'])})")
             + f" ({gaits_s:.1f} s)")
    try:
        gait = os.path.abspath(gaits[protocol.CLOSED_LOOP_GAIT]["file"])
        runner = SimulationRunner(simulate, gait, os.path.abspath(runs_dir), backend)
        planned = protocol.planned_runs()
        series = [(c, contact, q) for c in protocol.LIMIT_CONTROLLERS
                  for contact in protocol.CONTACTS for q in protocol.LIMIT_RANGES]
        progress(f"{len(planned)} experiment runs, {len(series)} limit searches and the "
                 f"robustness analysis on {backend.workers()} Dask workers")
        with concurrent.futures.ThreadPoolExecutor(max_workers=len(series) + 2) as pool:
            robustness_future = pool.submit(
                robustness.run_analysis, backend, simulate, gait,
                robustness.protocol_settings(), grid, version,
                {"scheduler": a.scheduler or "LocalCluster", "workers": backend.workers()})
            runs_future = pool.submit(execute_runs, runner, planned)
            limit_futures = {key: pool.submit(limit_series, runner, *key) for key in series}
            runs = runs_future.result()
            progress(f"experiment runs done ({runner.count} runs so far)")
            limits = {key: f.result() for key, f in limit_futures.items()}
            progress(f"limit searches done ({runner.count} runs so far)")
            runs.update(execute_runs(runner, protocol.runs_at_pd_limits(runs, limits)))
            robust = robustness_future.result()
        progress(f"robustness analysis done ({robust['simulate_runs']} runs, "
                 f"{robust['elapsed_s']:.1f} s)")
    finally:
        backend.close()
    runs_s = time.monotonic() - started - gaits_s
    progress(f"{runner.count + robust['simulate_runs']} simulations in {runs_s:.1f} s")

    results = {
        "generated_by": "tools/experiments/experiments.py reproduce",
        "source_version": version,
        "machine": host, "jobs": a.jobs, "protocol": protocol.record(), "gaits": gaits,
        "gait_library": gait_library,
        "closed_loop_gait": protocol.CLOSED_LOOP_GAIT,
        "simulate_runs": runner.count, "runs_dir": runs_dir,
        "timing_s": {"gaits": gaits_s, "simulations": runs_s},
        "runs": runs, "limits": list(limits.values()),
        "robustness": a.robustness_out,
    }
    out = os.path.join(a.report_dir, "results.json")
    files.write_text_atomically(a.robustness_out, json.dumps(robust, indent=1) + "\n")
    files.write_text_atomically(out, json.dumps(results, indent=1) + "\n")
    progress(f"wrote {out} and {a.robustness_out}")


# --- Ad hoc subcommands ----------------------------------------------------------

def cell(value, digits):
    return "-" if value is None else f"{value:.{digits}f}"


def cases(a):
    with backend_from_flags(a) as backend:
        cases_on(a, SimulationRunner(a.simulate, a.gait, None, backend, a.extra))


def cases_on(a, runner):
    names = [protocol.case_name(q, v) for q, v in protocol.PD_CASES]
    summaries = runner.run_many({protocol.case_name(q, v): {q: v}
                                 for q, v in protocol.PD_CASES})
    print(f"simulate flags: {' '.join(a.extra)}\n")
    print("| case | fell | reason | at (s) | steps | sum u'u dt | speed last 2 s (m/s) "
          "| max f1h/f1v push | min f1v push (N) | Poincare err. first, last |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name in names:
        s = summaries[name]
        pe = s["poincare_error"]
        pe_text = "-" if not pe else f"{pe[0]:.3f}, {pe[-1]:.3f}"
        print(f"| {name} | {'yes' if s['fell'] else 'no'} | {s['fall_reason'] or '-'} "
              f"| {cell(s['fall_time'], 3)} | {s['steps']} | {cell(s['sum_sq_torque'], 1)} "
              f"| {cell(s['mean_speed_last_2s'], 3)} "
              f"| {cell(s['max_friction_ratio_push'], 2)} | {cell(s['min_f1v_push'], 0)} "
              f"| {pe_text} |")


def limits(a):
    with backend_from_flags(a) as backend:
        runner = SimulationRunner(a.simulate, a.gait, None, backend, a.extra)
        found = thread_map(lambda q: limit_series(runner, "flags", None, q, base_flags={}),
                           list(protocol.LIMIT_RANGES))
    json.dump({"simulate_flags": a.extra, "gait": a.gait, "limits": found}, sys.stdout,
              indent=1)
    print()


def progress(message):
    print(f"experiments: {message}", file=sys.stderr, flush=True)


def main():
    parser = cli.FlagParser(description=__doc__.split("\n")[0])
    add_backend_flags(parser)
    commands = parser.add_subparsers(dest="command", required=True)
    run = commands.add_parser("reproduce", help="the report's whole protocol")
    run.add_argument("--build_dir", default="build")
    run.add_argument("--data_dir", default=os.path.dirname(protocol.PAPER_GAIT_FLAGS),
                     help="the gaits' optimize_gait flagfiles (protocol.GAITS) and the "
                          "committed gaits")
    run.add_argument("--out_dir", default="build/reproduction",
                     help="every run's CSV and JSON (runs/), the tools' logs (logs/)")
    run.add_argument("--report_dir", default="report",
                     help="results.json and the regenerated gaits (gaits/)")
    run.add_argument("--robustness_out", default="",
                     help="the robustness analysis (docs/conventions.md §8; default: "
                          "--report_dir/robustness.json)")
    run.add_argument("--robustness_phases", type=int, default=4,
                     help="push phases of the step (robustness.py's default: 20)")
    run.add_argument("--robustness_push_step_ns", type=float, default=30.0,
                     help="the push scan's step, N*s")
    run.add_argument("--robustness_resolution_ns", type=float, default=2.0,
                     help="the push limits' bisection resolution, N*s")
    run.add_argument("--robustness_basin", type=int, default=3,
                     help="the basin slice: N leans x N ankle rates")
    for name in ("cases", "limits"):
        sub = commands.add_parser(name, help=f"the {name} with the flags after --")
        sub.add_argument("--simulate", default="build/tools/simulate")
        sub.add_argument("--gait", default=protocol.WALKING_GAIT)
        sub.add_argument("extra", nargs="*", help="flags for every simulate run")
    a = parser.parse_args()
    cli.at_least_one("jobs", a.jobs)
    try:
        {"reproduce": reproduce, "cases": cases, "limits": limits}[a.command](a)
    except (ExperimentError, files.InputError) as e:
        print(f"experiments: {e}", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()
