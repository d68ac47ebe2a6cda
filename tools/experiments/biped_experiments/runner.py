"""Runs build/tools/simulate: one simulation, or many through a pluggable map.

  with DaskMap(jobs) as backend:        # or DaskMap(scheduler="tcp://host:8786")
      runner = SimulationRunner(simulate, gait, runs_dir, backend)
      summaries = runner.run_many({name: flags, ...})   # one map over the backend
      summary = runner.run(name, flags)

The backend is anything with map(function, items) -> list of results in
order, calling `function` (a module-level function of plain, picklable
arguments: run_command, or a batch of runs such as limits.search_task) once
per item.  DaskMap is the one way the project runs many simulations: a
dask.distributed Client on a LocalCluster (one single-threaded worker process
per core) or on an existing cluster; SerialMap runs the items one after the
other in this process (a worker's batch, the tests' reference).  A fall is a
result (simulate exits 0 and says "fell"); any other failure of a tool is an
ExperimentError naming the run.

A task never raises across the cluster: run_command returns (exit code,
stdout, stderr) and the batches return {"error": message}, so that the
caller's ExperimentError is the one it raises (a class pickled to a worker
and back is not the caller's class).
"""
import concurrent.futures
import json
import os
import subprocess
import threading

# Names, not the module: a task's function travels by value with the globals
# it names, and the protocol module (its NamedTuple) does not pickle.
from biped_experiments.protocol import RUN_FLAGS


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


class SerialMap:
    """Runs the items one after the other in this process, in order."""

    def map(self, function, items, progress=None):
        results = []
        for item in items:
            results.append(function(item))
            if progress:
                progress(1)
        return results


# How long DaskMap waits for a scheduler before it calls it unreachable, s.
CONNECT_TIMEOUT_S = 10


class DaskMap:
    """The Dask backend: a dask.distributed Client on a LocalCluster of `jobs`
    single-threaded worker processes, or on the scheduler at `scheduler`
    ("tcp://host:port", a cluster started by dask-scheduler/dask-worker,
    dask-ssh or a job-queue system).  Every task is a Dask future
    (pure=False: each its own key); a task whose worker dies is run again on
    another one by the scheduler (distributed's allowed-failures), and gather
    returns one result per item, in order.  The functions (this package's)
    are pickled by value, so a worker needs only the simulate binary and the
    gait at the paths the tasks name.  Any number of threads may call map at
    once (the limit searches do).  Start it once per process (a LocalCluster
    costs ~2 s); close() or use it as a context manager."""

    def __init__(self, jobs=None, scheduler=None, connect_timeout_s=CONNECT_TIMEOUT_S):
        import logging

        import cloudpickle
        import distributed

        import biped_experiments
        cloudpickle.register_pickle_by_value(biped_experiments)
        self._distributed = distributed
        self.scheduler = scheduler
        self.cluster = None
        if scheduler:
            try:
                self.client = distributed.Client(scheduler, timeout=connect_timeout_s,
                                                 set_as_default=False)
            except (OSError, TimeoutError, ValueError) as e:
                raise SchedulerError(f"cannot connect to {scheduler}: {e}") from None
        else:
            self.cluster = distributed.LocalCluster(
                n_workers=jobs or os.cpu_count(), threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address=":0", silence_logs=logging.ERROR)
            try:
                self.client = distributed.Client(self.cluster, set_as_default=False)
            except BaseException:
                self.cluster.close()
                raise

    def workers(self):
        """How many workers the scheduler has now."""
        return len(self.client.scheduler_info()["workers"])

    def map(self, function, items, progress=None):
        """function over items on the cluster; the results in order.
        progress(n), when given, is called as tasks finish."""
        items = list(items)
        if not items:
            return []
        # A local function: Dask's pickle falls back to cloudpickle for it,
        # which takes `function` (this package's, registered) by value.
        def call(item, function=function):
            return function(item)
        futures = self.client.map(call, items, pure=False)
        if progress:
            for _ in self._distributed.as_completed(futures, loop=self.client.loop):
                progress(1)
        return self.client.gather(futures)

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


class SchedulerError(Exception):
    """The scheduler given by --scheduler cannot be reached."""


def add_backend_flags(parser):
    """--jobs and --scheduler, the flags of every script that runs many
    simulations."""
    parser.add_argument("--jobs", type=int, default=os.cpu_count(),
                        help="LocalCluster workers (simulate processes at a time)")
    parser.add_argument("--scheduler", default="",
                        help="tcp://host:port of a running Dask scheduler (dask-scheduler, "
                             "dask-ssh, a job queue); empty: a LocalCluster of --jobs workers")
    parser.add_argument("--scheduler_timeout_s", type=float, default=CONNECT_TIMEOUT_S,
                        help="how long to try to reach --scheduler, s")


def backend_from_flags(a):
    """The DaskMap the flags ask for; an unreachable scheduler is a bad flag
    (one line naming it, exit 2)."""
    from biped_experiments import cli
    cli.at_least_one("jobs", a.jobs)
    if a.scheduler and "://" not in a.scheduler:
        cli.flag_error("scheduler", f"'{a.scheduler}' is not an address like tcp://host:port")
    if not 0 < a.scheduler_timeout_s < float("inf"):
        cli.flag_error("scheduler_timeout_s", "must be a finite number > 0")
    try:
        return DaskMap(jobs=a.jobs, scheduler=a.scheduler or None,
                       connect_timeout_s=a.scheduler_timeout_s)
    except SchedulerError as e:
        cli.flag_error("scheduler", str(e))


def run_command(args):
    """Runs one command; returns (exit code, stdout, stderr).  A command that
    cannot start (no such file on the worker) is exit 127 with the reason."""
    try:
        done = subprocess.run(args, capture_output=True, text=True)
    except OSError as e:
        return 127, "", f"{args[0]}: {e.strerror}"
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
        self.base_flags = dict(RUN_FLAGS if base_flags is None else base_flags)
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
