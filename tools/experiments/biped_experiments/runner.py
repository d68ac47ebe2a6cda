"""Runs build/tools/simulate: one simulation, or many through a pluggable map.

  runner = SimulationRunner(simulate, gait, runs_dir, ThreadPoolMap(jobs))
  summaries = runner.run_many({name: flags, ...})   # one map over the backend
  summary = runner.run(name, flags)

The backend is anything with map(function, items) -> list of results in
order, calling `function` (a module-level function of picklable arguments:
run_command) once per item; ThreadPoolMap runs them in threads, at most `jobs`
at a time.  A fall is a result (simulate exits 0 and says "fell"); any other
failure of a tool is an ExperimentError naming the run.
"""
import concurrent.futures
import json
import os
import subprocess
import threading

from biped_experiments import protocol


class ExperimentError(Exception):
    """A tool failed (not a fall): the message names the run."""


def tool_path(build_dir, name):
    """build_dir/tools/<name>, or an ExperimentError when it is not built."""
    path = os.path.join(build_dir, "tools", name)
    if not os.access(path, os.X_OK):
        raise ExperimentError(f"{path}: not built (run tools/scripts/build.sh)")
    return path


def thread_map(function, items):
    """Runs function over items, each in its own thread; returns the results
    in order.  For orchestration (searches waiting on simulations); the
    simulations themselves go through a runner's backend."""
    items = list(items)
    with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, len(items))) as pool:
        return list(pool.map(function, items))


class ThreadPoolMap:
    """The local backend: every item in its own thread, at most `jobs` calls
    running at a time over all the maps in progress (any number of threads
    may call map, as the limit searches do)."""

    def __init__(self, jobs):
        self.jobs = jobs
        self._slots = threading.Semaphore(jobs)

    def _throttled(self, function):
        def call(item):
            with self._slots:
                return function(item)
        return call

    def map(self, function, items):
        return thread_map(self._throttled(function), items)


def run_command(args):
    """Runs one command; returns (exit code, stdout, stderr)."""
    done = subprocess.run(args, capture_output=True, text=True)
    return done.returncode, done.stdout, done.stderr


def format_value(value):
    """A flag value as simulate reads it back exactly."""
    return repr(float(value)) if isinstance(value, float) else str(value)


def flag_args(flags):
    """['--key=value', ...] of a {flag: value} object."""
    return [f"--{key}={format_value(value)}" for key, value in flags.items()]


class SimulationRunner:
    """Runs simulate on one gait with the protocol's RUN_FLAGS and extra_flags
    before each run's own; writes <name>.json (and <name>.csv) into runs_dir
    when one is given."""

    def __init__(self, simulate, gait, runs_dir, backend, extra_flags=(), write_csv=True,
                 base_flags=None):
        self.simulate = simulate
        self.gait = gait
        self.runs_dir = runs_dir
        self.backend = backend
        self.extra_flags = list(extra_flags)
        self.write_csv = write_csv
        self.base_flags = dict(protocol.RUN_FLAGS if base_flags is None else base_flags)
        self._lock = threading.Lock()
        self.count = 0

    def command(self, name, flags):
        args = [self.simulate, f"--gait={self.gait}"] + flag_args(self.base_flags)
        args += self.extra_flags + flag_args(flags)
        if self.runs_dir:
            args.append(f"--summary_json={os.path.join(self.runs_dir, name + '.json')}")
            if self.write_csv:
                args.append(f"--out_csv={os.path.join(self.runs_dir, name + '.csv')}")
        return args

    def run_many(self, planned):
        """Runs {name: flags} through the backend; returns {name: summary}."""
        names = list(planned)
        commands = [self.command(name, planned[name]) for name in names]
        done = self.backend.map(run_command, commands)
        with self._lock:
            self.count += len(names)
        return {name: self._summary(name, args, *result)
                for name, args, result in zip(names, commands, done)}

    def run(self, name, flags):
        """Runs one simulation; returns its summary (dict)."""
        return self.run_many({name: flags})[name]

    @staticmethod
    def _summary(name, args, returncode, stdout, stderr):
        if returncode != 0:
            last = (stderr.strip().splitlines() or ["(no message)"])[-1]
            raise ExperimentError(f"run {name}: {' '.join(args)}: exit {returncode}: {last}")
        try:
            return json.loads(stdout)
        except ValueError as e:
            raise ExperimentError(f"run {name}: simulate's summary is not JSON: {e}")
