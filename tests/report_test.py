#!/usr/bin/python3
"""Tests of the reproduction report's scripts (ctest: report_test).

  * tools/make_report.py on small hand-made inputs in a temporary folder:
    it writes REPORT.md from them, and a missing or malformed input (file,
    JSON, field, figure, gait) fails with exit code 2 and one line naming the
    file and what is wrong, leaving no REPORT.md (and an older one untouched).
  * tools/experiments.py's limit search on a made-up survival function,
    monotonic and not.
  * tools/plotting/biped_plot.py's kinematics against inspect_model.

  /usr/bin/python3 tests/report_test.py [--inspect_model=build/tools/inspect_model]
"""
import json
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOLS = os.path.join(ROOT, "tools")
sys.path.insert(0, os.path.join(TOOLS, "experiments"))
sys.path.insert(0, os.path.join(TOOLS, "plotting"))
import biped_plot  # noqa: E402
import experiments  # noqa: E402

MAKE_REPORT = os.path.join(TOOLS, "experiments", "make_report.py")


def take_flag(name):
    """Removes --name=value from sys.argv (unittest's own parser follows) and
    returns the value, or None."""
    for arg in sys.argv[1:]:
        if arg.startswith(f"--{name}="):
            sys.argv.remove(arg)
            return arg.split("=", 1)[1]
    return None


INSPECT_MODEL = take_flag("inspect_model")

GAIT_CSV = """# T=0.8
# N=2
# vd=0.5
# cost=0.17
# step_length=0.43
# mean_speed=0.5
t,q1,q2,q3,q4,q5,qd1,qd2,qd3,qd4,qd5,qdd1,qdd2,qdd3,qdd4,qdd5,u1,u2,u3,u4,u5
0,-0.25,-0.07,0.41,0.16,0.07,0,0,0,0,0,0,0,0,0,0,0,1,2,3,4
0.4,0,-0.2,0.3,-0.1,0.3,0,0,0,0,0,0,0,0,0,0,0,1,2,3,4
0.8,0.32,-0.07,-0.16,-0.41,0.0721,0,0,0,0,0,0,0,0,0,0,0,1,2,3,4
"""
CONTACTS = ("pinned", "unilateral")
# The made-up costs of the runs the paper compares; the report must show them.
RHC_COST_17 = 1234.5
PD_LIMIT_NS = 3.5


def summary(fell=False, cost=8000.0, impulse_ns=0.0, torso=1.0):
    return {
        "controller": "rhc", "start": "gait", "fell": fell,
        "fall_reason": "scuffing" if fell else None, "fall_time": 1.5 if fell else None,
        "fall_detail": None, "steps": 3 if fell else 6, "duration": 1.5 if fell else 6.0,
        "sum_sq_torque": cost, "mean_speed_last_2s": 0.48, "max_abs_xcop": 0.05,
        "poincare_error": [0.5, 0.4, 0.3], "solve_us": {"median": 50, "p99": 500, "max": 900},
        "impact_times": [0.86, 1.72, 2.6], "step_lengths": [0.43, 0.43, 0.43],
        "max_friction_ratio": 0.3, "max_friction_ratio_push": 0.4, "min_f1v": -10.0,
        "min_f1v_push": -10.0, "pull_time": 0.0, "final_hip_x": 2.9,
        "options": {"impulse_ns": impulse_ns, "impulse_time_s": 2.21,
                    "impulse_duration_s": 0.01, "torso_mass_scale": torso},
    }


def limit(controller, contact, quantity, value, first_fall):
    brief = {"fell": False, "fall_reason": None, "fall_time": None, "steps": 6,
             "sum_sq_torque": 1.0}
    fall = dict(brief, fell=True, fall_reason="slip", fall_time=2.3, steps=2)
    return {"controller": controller, "contact": contact, "quantity": quantity,
            "range": {"lo": 0.0, "hi": 60.0, "step": 5.0, "tolerance": 0.5},
            "scan": [dict(brief, value=0.0), dict(fall, value=5.0)],
            "non_monotonic_survivals": [], "limit": value, "first_fall": first_fall,
            "largest_survived": value, "limit_run": brief, "first_fall_run": fall}


def make_results(folder):
    gaits = {}
    for label in ("literal", "landing"):
        path = os.path.join(folder, f"gait_{label}.csv")
        with open(path, "w") as f:
            f.write(GAIT_CSV)
        gaits[label] = {"file": path, "flags": ["--flagfile=data/paper_gait.flags"],
                        "header": {"T": "0.8", "step_length": "0.43", "mean_speed": "0.5"}}
    runs = {}

    def add(controller, case, contact, **kw):
        runs[f"{controller}_{case}_{contact}"] = {
            "controller": controller, "case": case, "contact": contact,
            "flags": {"controller": controller.split("-")[0], "contact": contact},
            "summary": summary(**kw)}

    for contact in CONTACTS:
        for controller in ("rhc", "rhc-tc10", "rhc-paper"):
            for case in ("E0", "E1", "E2", "E3"):
                add(controller, case, contact, impulse_ns=40.0 if case in ("E1", "E2") else 0.0)
        add("rhc", "impulse17", contact, cost=RHC_COST_17, impulse_ns=17.0)
        add("pd", "impulse17", contact, fell=True, cost=3000.0, impulse_ns=17.0)
        add("rhc", "torso1.2", contact, torso=1.2)
        add("pd", "torso1.2", contact, torso=1.2)
        add("rhc", f"impulse{PD_LIMIT_NS:g}", contact, impulse_ns=PD_LIMIT_NS)
        add("pd", f"impulse{PD_LIMIT_NS:g}", contact, impulse_ns=PD_LIMIT_NS)
    limits = [limit(c, contact, q, PD_LIMIT_NS if q == "impulse_ns" else 1.1,
                    PD_LIMIT_NS + 0.3 if q == "impulse_ns" else 1.11)
              for c in ("rhc", "pd") for contact in CONTACTS
              for q in ("impulse_ns", "torso_mass_scale")]
    protocol = {
        "duration_s": 6.0, "push_time_s": 2.21, "push_ns": 40.0,
        "pd_comparison_push_ns": 17.0, "pd_comparison_torso_scale": 1.2,
        "experiments": {"E0": {}, "E1": {"impulse_ns": 40.0}, "E2": {"impulse_ns": 40.0},
                        "E3": {"start": "rest"}},
        "controllers": {"rhc": {"controller": "rhc"},
                        "rhc-tc10": {"controller": "rhc", "rhc_horizon_s": 0.01},
                        "rhc-paper": {"controller": "rhc", "rhc_setting": "paper"},
                        "pd": {"controller": "pd"}},
        "experiment_controllers": ["rhc", "rhc-tc10", "rhc-paper"],
        "pd_cases": [["impulse_ns", 17.0], ["torso_mass_scale", 1.2]],
        "limit_ranges": {q: {"lo": 0.0, "hi": 60.0, "step": 5.0, "tolerance": 0.5}
                         for q in ("impulse_ns", "torso_mass_scale")},
    }
    return {"source_version": "test", "machine": {"cpu": "test cpu", "cores": 2, "load_average_1min": 0.5},
            "protocol": protocol, "gaits": gaits, "simulate_runs": len(runs),
            "runs_dir": "runs", "timing_s": {"gaits": 0.5, "simulations": 5.0},
            "runs": runs, "limits": limits}


class MakeReportTest(unittest.TestCase):

    def setUp(self):
        self._tmp = tempfile.TemporaryDirectory()
        self.folder = self._tmp.name
        self.results_path = os.path.join(self.folder, "results.json")
        self.figures_dir = os.path.join(self.folder, "figures")
        os.makedirs(self.figures_dir)
        self.manifest_path = os.path.join(self.figures_dir, "figures.json")
        self.report_path = os.path.join(self.folder, "REPORT.md")
        self.results = make_results(self.folder)
        with open(os.path.join(self.figures_dir, "tiny.png"), "wb") as f:
            f.write(b"\x89PNG tiny")
        self.manifest = {"elapsed_s": 1.0, "figures": [
            {"file": "tiny.png", "paper_figure": "Fig. 4", "caption": "a tiny figure"}]}

    def tearDown(self):
        self._tmp.cleanup()

    def write_inputs(self):
        with open(self.results_path, "w") as f:
            json.dump(self.results, f)
        with open(self.manifest_path, "w") as f:
            json.dump(self.manifest, f)

    def make_report(self):
        return subprocess.run(
            [sys.executable, MAKE_REPORT, f"--results={self.results_path}",
             f"--figures={self.manifest_path}", f"--out={self.report_path}"],
            capture_output=True, text=True)

    def assert_fails_naming(self, *fragments):
        done = self.make_report()
        self.assertEqual(done.returncode, 2, done.stderr)
        lines = done.stderr.strip().splitlines()
        self.assertEqual(len(lines), 1, done.stderr)
        for fragment in fragments:
            self.assertIn(fragment, lines[0])
        self.assertFalse(os.path.exists(self.report_path))
        self.assertEqual([f for f in os.listdir(self.folder) if ".tmp." in f], [])

    def test_writes_the_report_from_the_inputs(self):
        fallen = self.results["runs"]["rhc_E3_unilateral"]["summary"]
        fallen.update(summary(fell=True), fall_detail="|f1h| / f1v = 2 > mu = 1")
        self.write_inputs()
        done = self.make_report()
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(self.report_path) as f:
            report = f.read()
        self.assertIn("# Reproduction report", report)
        self.assertIn("9343.23", report)                 # the paper's number ...
        self.assertIn(f"{RHC_COST_17:.1f}", report)      # ... next to ours
        self.assertIn(f"impulse {PD_LIMIT_NS:g}", report)  # the comparison at the PD's limit
        self.assertIn("](figures/tiny.png)", report)
        self.assertIn("test cpu", report)
        self.assertIn("(\\|f1h\\| / f1v = 2 > mu = 1)", report)  # a '|' in a table cell

    def test_missing_results_file(self):
        self.write_inputs()
        os.remove(self.results_path)
        self.assert_fails_naming(self.results_path, "cannot read")

    def test_malformed_json(self):
        self.write_inputs()
        with open(self.results_path, "w") as f:
            f.write(json.dumps(self.results)[:100])
        self.assert_fails_naming(self.results_path, "not valid JSON")

    def test_missing_field(self):
        del self.results["runs"]["rhc_E1_pinned"]["summary"]["max_abs_xcop"]
        self.write_inputs()
        self.assert_fails_naming(self.results_path,
                                 "runs.rhc_E1_pinned.summary.max_abs_xcop: missing")

    def test_missing_run(self):
        del self.results["runs"]["pd_torso1.2_unilateral"]
        self.write_inputs()
        self.assert_fails_naming(self.results_path, "runs.pd_torso1.2_unilateral: missing")

    def test_wrong_type(self):
        self.results["runs"]["rhc_E0_pinned"]["summary"]["fell"] = "no"
        self.write_inputs()
        self.assert_fails_naming(self.results_path, "runs.rhc_E0_pinned.summary.fell",
                                 "expected true or false")

    def test_missing_limit_search(self):
        self.results["limits"] = self.results["limits"][1:]
        self.write_inputs()
        self.assert_fails_naming(self.results_path, "limits", "no limit search")

    def test_missing_figure(self):
        self.manifest["figures"].append({"file": "absent.png", "paper_figure": "Fig. 5",
                                         "caption": "not drawn"})
        self.write_inputs()
        self.assert_fails_naming(self.manifest_path, "absent.png", "missing or empty")

    def test_malformed_gait(self):
        self.write_inputs()
        with open(self.results["gaits"]["literal"]["file"], "w") as f:
            f.write(GAIT_CSV.replace("qdd5,", ""))
        self.assert_fails_naming(self.results["gaits"]["literal"]["file"], "qdd5")

    def test_failure_leaves_the_previous_report(self):
        self.write_inputs()
        with open(self.report_path, "w") as f:
            f.write("previous report\n")
        del self.results["protocol"]
        self.write_inputs()
        done = self.make_report()
        self.assertEqual(done.returncode, 2)
        self.assertIn("protocol: missing", done.stderr)
        with open(self.report_path) as f:
            self.assertEqual(f.read(), "previous report\n")


class LimitSearchTest(unittest.TestCase):
    SEARCH = experiments.SearchRange(lo=0.0, hi=60.0, step=5.0, tolerance=0.5)

    @staticmethod
    def serial_map(function, items):
        return [function(x) for x in items]

    def search(self, survives_at):
        def survives(value):
            ok = survives_at(value)
            return ok, {"fell": not ok, "fall_reason": None if ok else "slip"}
        return experiments.find_limit(survives, self.SEARCH, self.serial_map)

    def test_monotonic(self):
        found = self.search(lambda v: v <= 23.2)
        self.assertLessEqual(found["limit"], 23.2)
        self.assertGreater(found["first_fall"], 23.2)
        self.assertLessEqual(found["first_fall"] - found["limit"], self.SEARCH.tolerance)
        self.assertEqual(found["non_monotonic_survivals"], [])
        self.assertEqual(found["largest_survived"], found["limit"])

    def test_non_monotonic(self):
        found = self.search(lambda v: v <= 12.0 or 24.0 <= v <= 31.0)
        self.assertLessEqual(12.0 - found["limit"], self.SEARCH.tolerance)
        self.assertEqual(found["non_monotonic_survivals"], [25.0, 30.0])
        self.assertLessEqual(found["largest_survived"], 31.0)
        self.assertLessEqual(31.0 - found["largest_survived"], self.SEARCH.tolerance)

    def test_ends_of_the_range(self):
        self.assertIsNone(self.search(lambda v: True)["limit"])
        falls_at_once = self.search(lambda v: False)
        self.assertIsNone(falls_at_once["limit"])
        self.assertEqual(falls_at_once["first_fall"], 0.0)


class KinematicsTest(unittest.TestCase):

    @unittest.skipIf(INSPECT_MODEL is None, "needs --inspect_model=PATH")
    def test_joint_positions_match_inspect_model(self):
        q = [0.1, -0.2, 0.1, -0.3, 0.2]
        done = subprocess.run([INSPECT_MODEL, "--q=" + ",".join(map(str, q)), "--qd=0,0,0,0,0"],
                              capture_output=True, text=True, check=True)
        model = json.loads(done.stdout)
        p = biped_plot.joint_positions(q)
        for ours, theirs in ((p["hip"], model["hip"]), (p["swing_foot"], model["swing_foot"])):
            for a, b in zip(ours, theirs):
                self.assertAlmostEqual(a, b, places=12)

    def test_relative_from_absolute(self):
        theta = [0.32, 0.25, 0.09, -0.32, -0.25]
        q = biped_plot.relative_from_absolute(theta)
        total = 0.0
        for t, angle in zip(theta, q):
            total += angle
            self.assertAlmostEqual(total, t, places=15)


if __name__ == "__main__":
    unittest.main()
