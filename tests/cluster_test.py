#!/usr/bin/python3
"""The Dask runner against a real cluster (ctest: cluster_test): a
dask-scheduler and two dask-worker processes started here on 127.0.0.1 (free
ports, every process bounded by timeouts and always torn down), with

  * a small robustness analysis (biped_experiments.robustness.analyse: E0,
    the push searches at two phases both ways, the torso range) on the
    cluster, on a LocalCluster and serially in this process: the same
    results, to the last bit;
  * a worker killed (SIGKILL) while it runs a task: every result comes back
    once, equal to the serial run's, and the marker files the tasks leave show
    the killed worker had started a task that the other one then ran again.

The workers run in an empty folder without this repository on their Python
path: the tasks' functions travel by value (runner.DaskMap), and a worker needs
only the simulate binary and the gait.

  /usr/bin/python3 tests/cluster_test.py --simulate=build/tools/simulate
"""
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
sys.path.insert(0, os.path.join(ROOT, "tools", "experiments"))
from biped_experiments import protocol, robustness  # noqa: E402
from biped_experiments.runner import (DaskMap, SerialMap, SimulationRunner,  # noqa: E402
                                      run_command)


def take_flag(name):
    for arg in sys.argv[1:]:
        if arg.startswith(f"--{name}="):
            sys.argv.remove(arg)
            return arg.split("=", 1)[1]
    return None


SIMULATE = os.path.abspath(take_flag("simulate") or os.path.join(ROOT, "build", "tools",
                                                                  "simulate"))
GAIT = os.path.join(ROOT, protocol.WALKING_GAIT)
START_TIMEOUT_S = 30     # the scheduler and both workers up
STOP_TIMEOUT_S = 10      # each process, after SIGTERM, before SIGKILL
DASK_SCHEDULER = shutil.which("dask-scheduler") or "/usr/bin/dask-scheduler"
DASK_WORKER = shutil.which("dask-worker") or "/usr/bin/dask-worker"

# The small analysis: the working RHC, 3 s runs, two push phases each way and
# the torso range, coarsely.
SETTINGS = [robustness.Setting("rhc", {"controller": "rhc"})]
GRID = robustness.Grid(phases=2, push_max_ns=90.0, push_step_ns=30.0, push_fine_max_ns=30.0,
                       push_fine_step_ns=30.0, resolution_ns=10.0,
                       torso_min=0.5, torso_max=2.0, torso_step=0.5, torso_resolution=0.2,
                       duration_s=3.0, parts=("push", "torso"))


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def without_timings(result):
    """A run_command result with the summary's wall-clock fields (solve_us)
    left out: the rest is deterministic."""
    import json
    code, out, err = result
    summary = json.loads(out)
    summary.pop("solve_us")
    return code, summary, err


def marked_run(spec):
    """A task that leaves a marker (its item, its worker's pid) when it
    starts, then runs the command (pickled by value: this is __main__)."""
    with open(os.path.join(spec["dir"], f"{spec['item']}.{os.getpid()}"), "w"):
        pass
    return run_command(spec["args"])


class Cluster:
    """dask-scheduler and two single-threaded dask-worker processes (no
    nanny: a killed worker stays dead) on 127.0.0.1."""

    def __init__(self):
        self.folder = tempfile.mkdtemp(prefix="cluster_test_")
        self.address = f"tcp://127.0.0.1:{free_port()}"
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        self.log = open(os.path.join(self.folder, "cluster.log"), "w")
        self.processes = []
        port = self.address.rsplit(":", 1)[1]
        try:  # a failed start stops what did start (setUp's cleanup is not registered yet)
            self._start([DASK_SCHEDULER, "--host", "127.0.0.1", "--port", port,
                         "--no-dashboard", "--idle-timeout", "300"], env)
            for k in range(2):
                self._start([DASK_WORKER, self.address, "--nthreads", "1", "--no-nanny",
                             "--no-dashboard", "--host", "127.0.0.1", "--name", f"w{k}",
                             "--death-timeout", "60",
                             "--local-directory", os.path.join(self.folder, f"w{k}")], env)
        except BaseException:
            self.close()
            raise
        self.workers = {p.pid: p for p in self.processes[1:]}

    def _start(self, args, env):
        self.processes.append(subprocess.Popen(args, cwd=self.folder, env=env, stdout=self.log,
                                               stderr=subprocess.STDOUT,
                                               stdin=subprocess.DEVNULL))

    def connect(self):
        """A DaskMap on the scheduler once both workers are there."""
        deadline = time.monotonic() + START_TIMEOUT_S
        while True:
            try:
                backend = DaskMap(scheduler=self.address, connect_timeout_s=5)
                break
            except Exception:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        while backend.workers() < 2:
            if time.monotonic() > deadline:
                backend.close()
                raise AssertionError(f"2 workers not up in {START_TIMEOUT_S} s: "
                                     f"{open(self.log.name).read()[-2000:]}")
            time.sleep(0.1)
        return backend

    def close(self):
        for p in reversed(self.processes):
            if p.poll() is None:
                p.terminate()
        for p in self.processes:
            try:
                p.wait(timeout=STOP_TIMEOUT_S)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()
        self.log.close()
        shutil.rmtree(self.folder, ignore_errors=True)


def analysis(backend):
    return robustness.analyse(backend, SIMULATE, GAIT, SETTINGS, GRID)


class ClusterTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.serial = analysis(SerialMap())

    def setUp(self):
        self.cluster = Cluster()
        self.addCleanup(self.cluster.close)

    def test_cluster_local_cluster_and_serial_agree(self):
        backend = self.cluster.connect()
        self.addCleanup(backend.close)
        on_cluster = analysis(backend)
        with DaskMap(jobs=2) as local:
            on_local = analysis(local)
        results, runs = self.serial
        self.assertGreater(runs, 20)
        push_map = results["rhc"]["push_map"]
        self.assertEqual(len(push_map), GRID.phases)
        # Both directions bisected somewhere (a scan and a bisection ran).
        for direction in robustness.DIRECTIONS:
            self.assertTrue(any(p[direction].get("bisection") for p in push_map), direction)
        self.assertEqual(on_cluster, self.serial)
        self.assertEqual(on_local, self.serial)

    def test_a_killed_worker_loses_and_duplicates_nothing(self):
        backend = self.cluster.connect()
        self.addCleanup(backend.close)
        markers = os.path.join(self.cluster.folder, "markers")
        os.mkdir(markers)
        runner = SimulationRunner(SIMULATE, GAIT, None, SerialMap())
        # 8 runs of ~0.3 s each (10 s simulated with the RHC), pushes of
        # different sizes: each result is its own.
        items = [dict(dir=markers, item=k, args=runner.command(
            f"r{k}", {"controller": "rhc", "contact": "pinned", "duration_s": 10.0,
                      "impulse_ns": 2.0 * k})) for k in range(8)]
        expected = [without_timings(run_command(item["args"])) for item in items]
        self.assertEqual(len({json.dumps(e[1], sort_keys=True) for e in expected}), len(items))

        import threading
        results = {}
        thread = threading.Thread(target=lambda: results.update(
            done=backend.map(marked_run, items)), daemon=True)
        thread.start()
        victim = None
        deadline = time.monotonic() + START_TIMEOUT_S
        while victim is None:
            self.assertLess(time.monotonic(), deadline, "no task started")
            for name in os.listdir(markers):
                item, pid = map(int, name.split("."))
                if pid in self.cluster.workers:
                    victim = (item, pid)
                    break
            time.sleep(0.02)
        os.kill(victim[1], signal.SIGKILL)
        thread.join(timeout=120)
        self.assertFalse(thread.is_alive(), "the map did not finish after the kill")
        self.assertEqual(self.cluster.workers[victim[1]].wait(timeout=STOP_TIMEOUT_S),
                         -signal.SIGKILL)
        done = [without_timings(r) for r in results["done"]]
        # One result per item, each the serial run's: nothing lost, nothing
        # duplicated or swapped.
        self.assertEqual(len(done), len(items))
        self.assertEqual(done, expected)
        # The killed worker's task ran again on the other worker.
        attempts = {}
        for name in os.listdir(markers):
            item, pid = map(int, name.split("."))
            attempts.setdefault(item, set()).add(pid)
        self.assertIn(victim[1], attempts[victim[0]])
        self.assertEqual(len(attempts[victim[0]]), 2, attempts)
        self.assertEqual(set(attempts), set(range(len(items))))


ROBUSTNESS = os.path.join(ROOT, "tools", "experiments", "robustness.py")


class RobustnessToolTest(unittest.TestCase):
    """tools/experiments/robustness.py end to end on a tiny grid, and what
    bad input gets: one line naming it, exit 2, no output."""

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory()
        self.addCleanup(self._tmp.cleanup)
        self.out = os.path.join(self._tmp.name, "robustness.json")
        self.figure = os.path.join(self._tmp.name, "push_map.png")

    def run_tool(self, *flags):
        return subprocess.run([sys.executable, "-W", "ignore", ROBUSTNESS, f"--simulate={SIMULATE}",
                               f"--gait={GAIT}", f"--out={self.out}", f"--figure={self.figure}",
                               "--jobs=2"] + list(flags),
                              capture_output=True, text=True, timeout=120)

    def assert_fails_naming(self, fragment, *flags):
        done = self.run_tool(*flags)
        self.assertEqual(done.returncode, 2, done.stderr)
        lines = done.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, done.stderr)
        self.assertIn(fragment, lines[0])
        self.assertFalse(os.path.exists(self.out))
        self.assertFalse(os.path.exists(self.figure))

    def test_a_tiny_analysis(self):
        done = self.run_tool("--controllers=rhc", "--phases=1", "--push_step_ns=60",
                             "--push_fine_max_ns=60", "--push_fine_step_ns=60",
                             "--resolution_ns=20", "--duration_s=3", "--parts=push,floquet")
        self.assertEqual(done.returncode, 0, done.stderr)
        self.assertIn("1/3 tasks", done.stderr)          # the progress bar
        with open(self.out) as f:
            doc = json.load(f)
        entry = doc["results"]["rhc"]
        self.assertEqual(len(entry["push_map"]), 1)
        floquet = entry["floquet"]
        self.assertTrue(floquet["converged"])
        self.assertEqual(len(floquet["moduli"]), 9)
        self.assertLess(floquet["largest_modulus"], 1.0)     # the gait is stable
        self.assertLess(floquet["off_surface"], 1e-6)
        self.assertLess(floquet["step_check"]["difference"], 1e-2)
        self.assertEqual(entry["summary"]["largest_multiplier"], floquet["largest_modulus"])
        self.assertGreater(os.path.getsize(self.figure), 1000)

    def test_bad_input(self):
        self.assert_fails_naming("--phases", "--phases=0")
        self.assert_fails_naming("--resolution_ns", "--resolution_ns=nan")
        self.assert_fails_naming("--resolution_ns", "--resolution_ns=1")   # >= the fine step
        self.assert_fails_naming("--bogus", "--bogus=1")
        self.assert_fails_naming("--controllers", "--controllers=nobody")
        self.assert_fails_naming("--parts", "--parts=push,dreams")
        self.assert_fails_naming("--simulate", "--simulate=/nonexistent/simulate")
        self.assert_fails_naming("/nonexistent/gait.csv", "--gait=/nonexistent/gait.csv")
        self.assert_fails_naming("--out", "--out=/nonexistent/x.json")
        self.assert_fails_naming("--controller: unknown controller", "--", "--controller=foo")
        self.assert_fails_naming("--scheduler", "--scheduler=localhost")
        nobody = f"tcp://127.0.0.1:{free_port()}"   # nothing listens there
        self.assert_fails_naming(f"--scheduler: cannot connect to {nobody}",
                                 f"--scheduler={nobody}", "--scheduler_timeout_s=1")


if __name__ == "__main__":
    unittest.main()
