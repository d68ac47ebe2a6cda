#!/usr/bin/python3
"""Tests of the reproduction report's scripts (ctest: report_test).

  * tools/experiments/make_report.py on small inputs made from the protocol
    (biped_experiments.protocol) in a temporary folder: it writes REPORT.md
    from them, its labels name what the runs recorded, and a missing or
    malformed input (file, JSON, field, figure, gait) fails with exit code 2
    and one line naming the file and what is wrong, leaving no REPORT.md (and
    an older one untouched).
  * the limit search (biped_experiments.limits) on a made-up survival
    function, monotonic and not.
  * protocol.on_e0_orbit against tests/rhc_closed_loop_test.cc's rule.
  * biped_experiments.kinematics against inspect_model.

  /usr/bin/python3 tests/report_test.py [--inspect_model=build/tools/inspect_model]
"""
import json
import math
import os
import subprocess
import sys
import tempfile
import unittest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TOOLS = os.path.join(ROOT, "tools")
sys.path.insert(0, os.path.join(TOOLS, "experiments"))
from biped_experiments import (files, kinematics, library, limits, pd_readings,  # noqa: E402
                               protocol, robustness)

MAKE_REPORT = os.path.join(TOOLS, "experiments", "make_report.py")
GAIT_LIBRARY = os.path.join(ROOT, "data", "gait_library")
import speed_command  # noqa: E402  tools/experiments/speed_command.py


def take_flag(name):
    """Removes --name=value from sys.argv (unittest's own parser follows) and
    returns the value, or None."""
    for arg in sys.argv[1:]:
        if arg.startswith(f"--{name}="):
            sys.argv.remove(arg)
            return arg.split("=", 1)[1]
    return None


INSPECT_MODEL = take_flag("inspect_model")

GAIT_HEADER = {"T": "0.8", "N": "2", "vd": "0.5", "cost": "0.17", "step_length": "0.43",
               "mean_speed": "0.5", "min_swing_foot_height_m": "0.0123",
               "min_swing_foot_node": "1"}
GAIT_CSV = "".join(f"# {k}={v}\n" for k, v in GAIT_HEADER.items()) + """\
t,q1,q2,q3,q4,q5,qd1,qd2,qd3,qd4,qd5,qdd1,qdd2,qdd3,qdd4,qdd5,u1,u2,u3,u4,u5
0,-0.25,-0.07,0.41,0.16,0.07,0,0,0,0,0,0,0,0,0,0,0,1,2,3,4
0.4,0,-0.2,0.3,-0.1,0.3,0,0,0,0,0,0,0,0,0,0,0,1,2,3,4
0.8,0.32,-0.07,-0.16,-0.41,0.0721,0,0,0,0,0,0,0,0,0,0,0,1,2,3,4
"""
CONTACTS = protocol.CONTACTS
# The made-up costs of the runs the paper compares; the report must show them.
RHC_COST_17 = 1234.5
PD_LIMIT_NS = 3.5
# The made-up settings the controllers record; the report's labels must show them.
RHC_HORIZON_S = 0.042
PD_KP = 1234.0
# The made-up PD study: the closest reading, its recorded sampling period, the
# peaks of the figures' hip and centre of mass.
STUDY_BEST = 13
STUDY_PERIOD_S = 0.002
HIP_PEAK_MPS, COM_PEAK_MPS = 2.68, 0.95


def summary(flags, fell=False, cost=8000.0):
    """A simulate summary of a run with these flags (docs/conventions.md §8)."""
    controller = flags["controller"]
    s = {
        "controller": controller, "start": flags.get("start", "gait"), "fell": fell,
        "fall_reason": "scuffing" if fell else None, "fall_time": 1.5 if fell else None,
        "fall_detail": None, "steps": 3 if fell else 6, "duration": 1.5 if fell else 6.0,
        "sum_sq_torque": cost, "mean_speed_last_2s": 0.48, "max_abs_xcop": 0.05,
        "poincare_error": [0.5, 0.4, 0.3], "solve_us": {"median": 50, "p99": 500, "max": 900},
        "impact_times": [0.86, 1.72, 2.6], "step_lengths": [0.43, 0.43, 0.43],
        "max_friction_ratio": 0.3, "max_friction_ratio_push": 0.4, "min_f1v": -10.0,
        "min_f1v_push": -10.0, "pull_time": 0.0, "final_hip_x": 2.9,
        "options": {"duration_s": 6.0, "control_period_s": 0.01,
                    "impulse_ns": flags.get("impulse_ns", 0.0), "impulse_time_s": 2.21,
                    "impulse_duration_s": 0.01,
                    "torso_mass_scale": flags.get("torso_mass_scale", 1.0),
                    "contact": flags["contact"],
                    "friction_mu": None if flags["contact"] == "pinned" else 1.0,
                    "joint_limit_margin_rad": flags.get("joint_limit_margin_rad", 0.35)},
    }
    if controller == "rhc":
        s.update(rhc_horizon_s=flags.get("rhc_horizon_s", RHC_HORIZON_S),
                 rhc_endpoint_scale=10000.0, rhc_max_iterations=3)
    else:
        s.update(pd_settings())
    return s


def pd_settings(**changes):
    """A PD's settings as its summary records them."""
    return dict({"pd_kp": PD_KP, "pd_kd": 10.0, "pd_rate": "continuous",
                 "pd_ankle_torque_limit_nm": 50.0, "pd_knee_hip_torque_limit_nm": 500.0,
                 "pd_feedforward": True, "pd_reference": "time", "pd_past_end": "hold"},
                **changes)


def make_study():
    """pd_study.py's output, every reading made up: reading STUDY_BEST is the
    closest (17 N*s and x1.18), recorded as sampled every STUDY_PERIOD_S; the
    default PD is reading 0."""
    readings = []
    for k, flags in enumerate(pd_readings.readings()):
        best = k == STUDY_BEST
        settings = pd_settings(pd_rate="sampled" if best else "continuous")
        settings["options"] = {"control_period_s": STUDY_PERIOD_S if best else 0.01}
        impulse = limit("pd", "pinned", "impulse_ns", 17.0 if best else 5.0, 17.25)
        torso = limit("pd", "pinned", "torso_mass_scale", 1.18 if best else 1.1, 1.185)
        at = {q: {"value": v, "fell": not best, "fall_reason": None if best else "scuffing",
                  "fall_time": None if best else 3.0, "steps": 6, "sum_sq_torque": 9000.0}
              for q, v in pd_readings.TARGETS.items()}
        limits_found = {"impulse_ns": impulse, "torso_mass_scale": torso}
        readings.append({"index": k, "flags": flags, "settings": settings,
                         "limits": limits_found, "at_targets": at,
                         "score": pd_readings.score(limits_found)})
    return {"contact": "pinned", "run_flags": protocol.RUN_FLAGS,
            "searches": {q: vars(r) for q, r in pd_readings.SEARCHES.items()},
            "targets": pd_readings.TARGETS, "within": pd_readings.WITHIN,
            "scoring": pd_readings.SCORING, "readings": readings, "best": STUDY_BEST,
            "past_end_variant": None,
            "default_pd": {"label": "pd", "settings": readings[0]["settings"], "reading": 0},
            "simulate_runs": 100, "elapsed_s": 2.5}


def limit(controller, contact, quantity, value, first_fall):
    brief = {"fell": False, "fall_reason": None, "fall_time": None, "steps": 6,
             "sum_sq_torque": 1.0}
    fall = dict(brief, fell=True, fall_reason="slip", fall_time=2.3, steps=2)
    return {"controller": controller, "contact": contact, "quantity": quantity,
            "range": {"lo": 0.0, "hi": 60.0, "step": 5.0, "tolerance": 0.5},
            "scan": [dict(brief, value=0.0), dict(fall, value=5.0)],
            "non_monotonic_survivals": [], "limit": value, "first_fall": first_fall,
            "largest_survived": value, "limit_run": brief, "first_fall_run": fall}


def entries(planned):
    return {name: {"controller": run.controller, "case": run.case, "contact": run.contact,
                   "flags": run.flags, "summary": summary(run.flags)}
            for name, run in planned.items()}


def make_results(folder):
    """results.json of the whole protocol (experiments.py reproduce's shape),
    every run made up."""
    gaits = {}
    for label in protocol.GAITS:
        path = os.path.join(folder, f"gait_{label}.csv")
        with open(path, "w") as f:
            f.write(GAIT_CSV)
        gaits[label] = {"file": path, "flags": ["--flagfile=data/paper_gait.flags"],
                        "header": dict(GAIT_HEADER)}
    runs = entries(protocol.planned_runs())
    comparison = protocol.case_name("impulse_ns", protocol.PD_COMPARISON_PUSH_NS)
    for contact in CONTACTS:
        runs[protocol.run_name("rhc", comparison, contact)]["summary"]["sum_sq_torque"] = \
            RHC_COST_17
        pd = runs[protocol.run_name("pd", comparison, contact)]
        pd["summary"] = summary(pd["flags"], fell=True, cost=3000.0)
    limits = {(c, contact, q): limit(c, contact, q, PD_LIMIT_NS if q == "impulse_ns" else 1.1,
                                     PD_LIMIT_NS + 0.3 if q == "impulse_ns" else 1.11)
              for c in protocol.LIMIT_CONTROLLERS for contact in CONTACTS
              for q in protocol.LIMIT_RANGES}
    runs.update(entries(protocol.runs_at_pd_limits(runs, limits)))
    return {"source_version": "test",
            "machine": {"cpu": "test cpu", "cores": 2, "load_average_1min": 0.5}, "jobs": 3,
            "protocol": protocol.record(), "gaits": gaits,
            "closed_loop_gait": protocol.CLOSED_LOOP_GAIT, "simulate_runs": len(runs),
            "runs_dir": "runs", "timing_s": {"gaits": 0.5, "simulations": 5.0},
            "runs": runs, "limits": list(limits.values())}


def push_limit(limit, first_fall, non_monotonic=()):
    """A push search's result as the analysis keeps it."""
    return {"range": {"lo": 0.0, "hi": 120.0, "step": 30.0, "tolerance": 4.0}, "limit": limit,
            "first_fall": first_fall, "non_monotonic_survivals": list(non_monotonic)}


ROBUST_MIN_FORWARD_NS = 46.25
ROBUST_TORSO_UPPER = 1.8625
ROBUST_MULTIPLIER = 0.07584


def make_robustness():
    """The robustness analysis' JSON (biped_experiments/robustness.py), made
    up: the working RHC with a push map (forward 60 then 46.25 N*s, backward
    15.5 then past the scan's top), the torso range (the lower end past the
    scan), a Floquet result and a basin; the paper's RHC falls undisturbed."""
    grid = robustness.Grid(phases=2, push_step_ns=30.0, resolution_ns=4.0)
    rhc = {"push_map": [
        {"phase": 0.0, "time_s": 1.7, "forward": push_limit(60.0, 64.0),
         "backward": push_limit(15.5, 19.0, non_monotonic=[60.0])},
        {"phase": 0.5, "time_s": 2.1, "forward": push_limit(ROBUST_MIN_FORWARD_NS, 50.0),
         "backward": push_limit(None, None)}],
        "torso": {"lower": dict(push_limit(None, None), range={"hi": 0.9}),
                  "upper": dict(push_limit(0.8625, 0.87), limit_scale=ROBUST_TORSO_UPPER)},
        "floquet": {"largest_modulus": ROBUST_MULTIPLIER, "fd_step": 1e-6,
                    "fixed_point_residual": 3e-10,
                    "step_check": {"fd_step": 1e-5, "largest_modulus": 0.07585}},
        "basin": {"cells": [[{"outcome": "walks"}, {"outcome": "falls"}],
                            [{"outcome": "stands"}, {"outcome": "walks"}]]}}
    results = {label: {"flags": c.flags, "description": c.description}
               for label, c in protocol.CONTROLLERS.items()}
    results["rhc"].update(rhc)
    for label in results:
        if label != "rhc":
            results[label]["note"] = "falls undisturbed (hip_too_low at 1.870 s)"
    for entry in results.values():
        entry["summary"] = robustness.summarize(entry)
    return {"grid": dict(vars(grid), parts=list(grid.parts)),
            "push_range": vars(grid.push_range()),
            "paper_marks_ns": {"push": 40.0, "pd_comparison": 17.0}, "results": results,
            "simulate_runs": 123, "elapsed_s": 4.5}


class RobustnessTest(unittest.TestCase):

    def test_summary_is_the_minimum_over_the_phases(self):
        row = make_robustness()["results"]["rhc"]["summary"]
        self.assertEqual(row["push_min_forward_ns"], ROBUST_MIN_FORWARD_NS)
        self.assertEqual(row["push_min_forward_phase"], 0.5)
        self.assertEqual(row["push_min_backward_ns"], 15.5)
        self.assertEqual(row["push_capped_backward"], 1)
        self.assertEqual(row["non_monotonic_phases"], [["backward", 0.0]])
        self.assertTrue(row["torso_lower_capped"])
        self.assertAlmostEqual(row["torso_lower_scale"], 0.1)
        self.assertEqual(row["torso_upper_scale"], ROBUST_TORSO_UPPER)
        self.assertEqual(row["largest_multiplier"], ROBUST_MULTIPLIER)

    def test_the_push_scan_is_fine_then_coarse(self):
        scan = limits.TwoStepRange(lo=0.0, hi=95.0, step=30.0, tolerance=0.5, fine_hi=10.0,
                                   fine_step=2.5)
        self.assertEqual(scan.grid(), [0.0, 2.5, 5.0, 7.5, 10.0, 40.0, 70.0, 95.0])
        found = limits.find_limit(lambda v: (v < 4.0 or 8.0 < v < 50.0, {}), scan,
                                  LimitSearchTest.serial_map)
        self.assertLessEqual(found["limit"], 4.0)         # the fall at 5 ...
        self.assertGreater(found["limit"], 3.5)
        self.assertEqual(found["non_monotonic_survivals"], [10.0, 40.0])  # ... and the island

    def test_push_times_cover_one_step(self):
        self.assertEqual(limits.step_push_times([0.8, 1.7, 2.5, 3.3], 4), [1.7, 1.9, 2.1, 2.3])
        self.assertIsNone(limits.step_push_times([0.8, 1.7], 4))

    def test_transverse_multipliers_drop_the_normal_direction(self):
        import numpy as np
        rng = np.random.default_rng(3)
        normal = np.zeros(10)
        normal[:5] = rng.normal(size=5)
        normal /= np.linalg.norm(normal)
        basis = np.linalg.svd(normal.reshape(10, 1), full_matrices=True)[0][:, 1:]
        known = np.array([0.9, -0.5, 0.3, 0.2, 0.1, 0.05, 0.0, 0.0, 0.0])
        mix = rng.normal(size=(9, 9))
        inner = mix @ np.diag(known) @ np.linalg.inv(mix)
        # Images on the tangent space, and a normal column that is mapped
        # onto it too (a start off the surface lands on it).
        jac = basis @ inner @ basis.T + np.outer(basis @ rng.normal(size=9), normal)
        values, off_surface = robustness.transverse_multipliers(jac, list(normal))
        self.assertLess(off_surface, 1e-12)
        self.assertEqual(len(values), 9)
        np.testing.assert_allclose(sorted(abs(v) for v in values), sorted(abs(known)),
                                   atol=1e-9)
        self.assertAlmostEqual(abs(values[0]), 0.9, places=9)

    def test_the_impact_surface_normal_is_the_foot_height_gradient(self):
        q = [-0.25, -0.07, 0.41, 0.16, 0.07]
        n = robustness.impact_surface_normal(q)
        self.assertAlmostEqual(sum(v * v for v in n), 1.0, places=12)
        self.assertEqual(n[5:], [0.0] * 5)
        # Moving along a tangent direction keeps the foot's height.
        tangent = [n[1], -n[0], 0.0, 0.0, 0.0]
        h0 = kinematics.joint_positions(q)["swing_foot"][1]
        h1 = kinematics.joint_positions([a + 1e-5 * t for a, t in zip(q, tangent)])[
            "swing_foot"][1]
        self.assertLess(abs(h1 - h0), 1e-9)


def make_speed_command():
    """speed_command.py's JSON for one RHC run that follows 0.5 -> 0.8 and
    one PD run that falls, and the settings' constant-speed runs."""
    def piece(t, v, windows, speeds, ends, reach):
        return {"t_s": t, "v_mps": v, "window_means_mps": windows, "step_speeds_mps": speeds,
                "step_end_times_s": ends, "reach_time_s": reach,
                "within_limit": reach is not None and reach <= 3.0}
    rhc = {"controller": "rhc", "contact": "pinned", "switch": "impact", "switch_times_s": [4.3],
           "push_time_s": None, "push_ns": 0.0, "fell": False, "fall_reason": None,
           "fall_time_s": None, "steps": 12,
           "solve_us": {"median": 18.25, "p99": 101.0, "max": 400.0},
           "pieces": [piece(0, 0.5, [0.5, 0.5], [0.5, 0.5], [0.9, 1.8], 0.9),
                      piece(4, 0.8, [0.7, 0.79], [0.6, 0.78, 0.79], [4.3, 4.9, 5.5], 2.75)]}
    pd = {"controller": "pd", "contact": "unilateral", "switch": "immediate",
          "switch_times_s": [4.0], "push_time_s": 4.0, "push_ns": 40.0, "fell": True,
          "fall_reason": "slip", "fall_time_s": 4.01, "steps": 4,
          "solve_us": {"median": 0.06, "p99": 0.1, "max": 1.0},
          "pieces": [piece(0, 0.5, [0.5, 0.5], [0.5], [0.9], 0.9),
                     piece(4, 0.8, [None, None], [], [], None)]}
    return {"gait_library": "data/gait_library", "library_speeds_mps": [0.3, 1.0],
            "speed_command": [[0, 0.5], [4, 0.8]], "duration_s": 8.0, "push_ns": 40.0,
            "controllers": ["rhc", "pd"], "contacts": ["pinned", "unilateral"],
            "switches": ["impact", "immediate"], "tolerance": 0.05, "window_s": 2.0,
            "reach_limit_s": 3.0, "runs": {"rhc_pinned_impact_nopush": rhc,
                                           "pd_unilateral_immediate_push4": pd},
            "constant": {"rhc_constant0.8": {"controller": "rhc", "v_mps": 0.8,
                                             "contact": "pinned", "fell": False,
                                             "fall_reason": None, "fall_time_s": None,
                                             "mean_speed_last_2s": 0.72}},
            "simulate_runs": 3, "elapsed_s": 1.5}


class SpeedCommandMeasureTest(unittest.TestCase):
    """speed_command.measure on a made-up walk: the hip at 0.5 m/s, then
    steps of 0.6, 0.7, 0.78, 0.79 m/s after a command of 0.8 at 2 s."""

    def walk(self, fell=False):
        impacts, speeds = [1.0, 2.0, 2.5, 3.0, 3.5, 4.0], [0.5, 0.5, 0.6, 0.7, 0.78, 0.79]
        ts, xs, t, x = [0.0], [0.0], 0.0, 0.0
        for end, v in zip(impacts, speeds):
            while t < end - 1e-9:
                t = round(t + 0.01, 10)
                x += 0.01 * v
                ts.append(t)
                xs.append(x)
        summary = {"fell": fell, "fall_time": 3.2 if fell else None, "impact_times": impacts}
        return summary, {"t": ts, "hip_x": xs}

    def test_windows_steps_and_the_time_to_within_5_percent(self):
        summary, columns = self.walk()
        pieces = speed_command.measure(summary, columns, [(0, 0.5), (2, 0.8)], 4.0)
        self.assertEqual(len(pieces), 2)
        self.assertAlmostEqual(pieces[0]["window_means_mps"][0], 0.5)
        # [2, 4) s: a window runs on past the next change.
        self.assertAlmostEqual(pieces[0]["window_means_mps"][1], (0.3 + 0.35 + 0.39 + 0.395) / 2)
        self.assertAlmostEqual(pieces[1]["window_means_mps"][0], (0.3 + 0.35 + 0.39 + 0.395) / 2)
        self.assertIsNone(pieces[1]["window_means_mps"][1])  # past the run's end
        self.assertEqual([round(v, 6) for v in pieces[1]["step_speeds_mps"]],
                         [0.6, 0.7, 0.78, 0.79])
        # 0.78 is the first within 5 % of 0.8 for good: its step ends at 3.5 s.
        self.assertAlmostEqual(pieces[1]["reach_time_s"], 1.5)
        self.assertTrue(pieces[1]["within_limit"])
        self.assertAlmostEqual(pieces[0]["reach_time_s"], 1.0)

    def test_a_fall_ends_the_piece(self):
        summary, columns = self.walk(fell=True)
        pieces = speed_command.measure(summary, columns, [(0, 0.5), (2, 0.8)], 4.0)
        self.assertIsNone(pieces[1]["reach_time_s"])
        self.assertIsNone(pieces[1]["window_means_mps"][0])
        self.assertEqual(len(pieces[1]["step_speeds_mps"]), 2)  # the steps before 3.2 s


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
        self.study_path = os.path.join(self.folder, "pd_study.json")
        self.study = make_study()
        self.robustness_path = os.path.join(self.folder, "robustness.json")
        self.robustness = make_robustness()
        with open(os.path.join(self.figures_dir, "tiny.png"), "wb") as f:
            f.write(b"\x89PNG tiny")
        point = {"x_rel_min": -0.2, "x_rel_max": 0.2, "max_vx_before_push": 0.7,
                 "peak_time": 2.22}
        self.manifest = {"elapsed_s": 1.0, "figures": [
            {"file": "tiny.png", "paper_figure": "Fig. 4", "caption": "a tiny figure"},
            {"file": "tiny.png", "paper_figure": "Fig. 5", "caption": "hip and CoM",
             "runs": ["rhc_E1_pinned"],
             "hip_and_com": {"hip": dict(point, peak_vx_after_push=HIP_PEAK_MPS),
                             "com": dict(point, peak_vx_after_push=COM_PEAK_MPS)}}]}

    def tearDown(self):
        self._tmp.cleanup()

    def write_inputs(self):
        with open(self.results_path, "w") as f:
            json.dump(self.results, f)
        with open(self.manifest_path, "w") as f:
            json.dump(self.manifest, f)
        with open(self.study_path, "w") as f:
            json.dump(self.study, f)
        with open(self.robustness_path, "w") as f:
            json.dump(self.robustness, f)

    def make_report(self, extra=()):
        return subprocess.run(
            [sys.executable, MAKE_REPORT, f"--results={self.results_path}",
             f"--pd_study={self.study_path}", f"--figures={self.manifest_path}",
             f"--robustness={self.robustness_path}", f"--out={self.report_path}"] + list(extra),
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
        fallen = self.results["runs"]["rhc_E3_unilateral"]
        fallen["summary"] = dict(summary(fallen["flags"], fell=True),
                                 fall_detail="|f1h| / f1v = 2 > mu = 1")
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

    def report(self, flags=()):
        self.write_inputs()
        done = self.make_report(list(flags))
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(self.report_path) as f:
            return f.read()

    def test_labels_name_what_the_runs_recorded(self):
        report = self.report()
        self.assertIn(f"Tc = {1000 * RHC_HORIZON_S:g} ms", report)     # rhc_horizon_s
        self.assertIn("Tc = 10 ms", report)                # rhc-tc10's flag, recorded
        self.assertIn(f"Kp {PD_KP:g}, Kd 10", report)      # pd_kp, pd_kd
        self.assertIn("unilateral foot, μ = 1", report)    # options.friction_mu
        self.assertIn("3 at a time", report)               # results.json's jobs
        for run in self.results["runs"].values():
            run["summary"]["options"]["impulse_time_s"] = 2.5
        self.assertIn("40 N·s push at 2.5 s", self.report())

    def test_pd_study_and_hip_or_com(self):
        report = self.report()
        self.assertIn(f"| {STUDY_BEST} (closest) | sampled every {1000 * STUDY_PERIOD_S:g} ms",
                      report)                                  # labels from the settings
        self.assertIn("| 0 (the report's `pd`) |", report)
        self.assertIn(f"Reading {STUDY_BEST} comes within 25% of both", report)  # x1.18: 10 %
        self.assertIn(f"hip {HIP_PEAK_MPS:.2f} m/s, centre of mass {COM_PEAK_MPS:.2f} m/s",
                      report)
        self.assertIn("support the centre of mass", report)

    def test_robustness_section(self):
        report = self.report()
        self.assertIn("## Robustness over the whole step", report)
        self.assertIn(f"| `rhc` | **{ROBUST_MIN_FORWARD_NS:g}** (phase 0.50, falls at 50) | "
                      "**15.5** (phase 0.00, falls at 19); ≥ 120 at 1 phase | ≤ ×0.1 … ×1.86 | "
                      f"**{ROBUST_MULTIPLIER:.4f}**", report)
        self.assertIn("| 2 of 4 |", report)
        self.assertIn("| `rhc-paper` | falls undisturbed (hip_too_low at 1.870 s) |", report)
        self.assertIn("123 simulations", report)
        self.assertIn("Survival above a fall", report)
        self.assertIn("`rhc` (backward 0.00).", report)

    def add_gait_library(self):
        folder = os.path.join(self.folder, "gait_library")
        os.makedirs(folder)
        lines = ["# generated_by: test", ",".join(library.INDEX_COLUMNS)]
        for vd, j1 in ((0.45, 0.1654321), (0.5, 0.1806082)):
            name = f"gait_vd{vd:.2f}.csv"
            with open(os.path.join(folder, name), "w") as f:
                f.write(GAIT_CSV)
            lines.append(f"{vd:.2f},{0.43 / vd!r},0.43,{j1!r},12.5,29.07,0.0123,{name}")
        with open(os.path.join(folder, library.INDEX_FILE), "w") as f:
            f.write("\n".join(lines) + "\n")
        self.results["gait_library"] = {
            "dir": folder, "flagfile": "data/experiment_gait.flags", "start_vd": 0.5,
            "wall_time_s": 1.234, "gaits": 2,
            "committed": {"dir": "data/gait_library", "differing_files": []}}
        with open(os.path.join(self.figures_dir, "gait_library.png"), "wb") as f:
            f.write(b"\x89PNG tiny")
        self.manifest["figures"].append({"file": "gait_library.png",
                                         "paper_figure": "Gait library",
                                         "caption": "the library"})
        return folder

    def test_gait_library_section(self):
        self.assertNotIn("## The gait library", self.report())  # none in the results
        self.add_gait_library()
        report = self.report()
        self.assertIn("## The gait library over walking speeds", report)
        self.assertIn("**1.23 s**", report)
        self.assertIn("byte for byte the committed `data/gait_library`", report)
        self.assertIn("| 0.45 | 0.9556 | 0.16543 | 12.5 | 29.1 | 0.0123 |", report)
        self.assertIn("Figure: `figures/gait_library.png`", report)
        self.results["gait_library"]["committed"]["differing_files"] = ["index.csv"]
        self.assertIn("**not** the committed `data/gait_library`: `index.csv` differ",
                      self.report())

    def test_gait_library_with_a_malformed_index(self):
        folder = self.add_gait_library()
        index = os.path.join(folder, library.INDEX_FILE)
        with open(index) as f:
            text = f.read()
        with open(index, "w") as f:
            f.write(text.replace("0.45,", "0.55,", 1))  # not ascending
        self.write_inputs()
        self.assert_fails_naming(index, "vd_mps not strictly ascending")
        os.remove(os.path.join(folder, "gait_vd0.50.csv"))
        with open(index, "w") as f:
            f.write(text)
        self.write_inputs()
        self.assert_fails_naming(os.path.join(folder, "gait_vd0.50.csv"), "cannot read")

    def test_speed_command_section_only_with_its_flag(self):
        self.assertNotIn("## Following a speed command", self.report())
        path = os.path.join(self.folder, "speed_command.json")
        doc = make_speed_command()
        with open(path, "w") as f:
            json.dump(doc, f)
        done = self.make_report([f"--speed_command={path}"])
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(self.report_path) as f:
            report = f.read()
        self.assertIn("## Following a speed command", report)
        self.assertIn("| `rhc` | pinned | impact | — | no | 0.700 (-12.5 %) | 0.790 (-1.3 %) | "
                      "**2.75** |", report)
        self.assertIn("| `pd` | unilateral | immediate | 40 N·s at 4 s | slip at 4.01 s | — | — "
                      "| not reached |", report)
        self.assertIn("`rhc` pinned impact: 0.5 → 0.500 m/s (+0.0 %), 0.8 → 0.790 m/s", report)
        self.assertIn("`rhc` at 0.8: 0.720 (-10.0 %)", report)
        self.assertIn("`rhc` median 18.2 … 18.2, p99 101 … 101", report)
        del doc["runs"]["rhc_pinned_impact_nopush"]["pieces"][1]["reach_time_s"]
        with open(path, "w") as f:
            json.dump(doc, f)
        os.remove(self.report_path)
        done = self.make_report([f"--speed_command={path}"])
        self.assertEqual(done.returncode, 2, done.stderr)
        self.assertIn(f"{path}: runs.rhc_pinned_impact_nopush.pieces.1.reach_time_s: missing",
                      done.stderr)
        self.assertFalse(os.path.exists(self.report_path))

    def test_speed_command_figure_is_linked_when_drawn(self):
        path = os.path.join(self.folder, "speed_command.json")
        with open(path, "w") as f:
            json.dump(make_speed_command(), f)
        line = "Figure: `figures/speed_command.png`"
        self.assertNotIn(line, self.report([f"--speed_command={path}"]))
        with open(os.path.join(self.figures_dir, "speed_command.png"), "wb") as f:
            f.write(b"\x89PNG tiny")
        self.manifest["figures"].append({"file": "speed_command.png",
                                         "paper_figure": "Speed command",
                                         "caption": "the step speeds"})
        self.assertIn(line, self.report([f"--speed_command={path}"]))

    def test_missing_robustness(self):
        self.write_inputs()
        os.remove(self.robustness_path)
        self.assert_fails_naming(self.robustness_path, "cannot read")

    def test_robustness_without_its_grid(self):
        del self.robustness["grid"]
        self.write_inputs()
        self.assert_fails_naming(self.robustness_path, "grid", "missing")

    def test_missing_pd_study(self):
        self.write_inputs()
        os.remove(self.study_path)
        self.assert_fails_naming(self.study_path, "cannot read")

    def test_runs_of_one_controller_that_disagree(self):
        self.results["runs"]["rhc_E2_pinned"]["summary"]["rhc_horizon_s"] = 0.05
        self.write_inputs()
        self.assert_fails_naming(self.results_path, "runs", "different settings",
                                 "rhc_E2_pinned")

    def test_gait_without_its_lowest_swing_foot(self):
        del self.results["gaits"]["landing"]["header"]["min_swing_foot_node"]
        self.write_inputs()
        self.assert_fails_naming(self.results_path, "gaits.landing.header",
                                 "min_swing_foot_node")

    def test_bad_flag_is_one_line(self):
        done = subprocess.run([sys.executable, MAKE_REPORT, "--resluts=x"],
                              capture_output=True, text=True)
        self.assertEqual(done.returncode, 2)
        self.assertEqual(len(done.stderr.strip().splitlines()), 1, done.stderr)
        self.assertIn("--resluts=x", done.stderr)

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


class SpeedCommandFigureTest(unittest.TestCase):
    """plot_report.draw_speed_command on a made-up experiment: a PNG and its
    manifest entry, or an InputError naming the file."""

    def setUp(self):
        sys.path.insert(0, os.path.join(TOOLS, "plotting"))
        import plot_report  # noqa: E402  (matplotlib: Debian's, /usr/bin/python3)
        self.plot_report = plot_report
        tmp = tempfile.TemporaryDirectory()
        self.addCleanup(tmp.cleanup)
        self.folder = tmp.name
        self.path = os.path.join(self.folder, "speed_command.json")

    def draw(self, doc):
        with open(self.path, "w") as f:
            json.dump(doc, f)
        return self.plot_report.draw_speed_command(self.path, self.folder)

    def test_draws_the_pinned_runs(self):
        entry = self.draw(make_speed_command())
        png = os.path.join(self.folder, entry["file"])
        self.assertEqual(entry["file"], "speed_command.png")
        self.assertGreater(os.path.getsize(png), 1000)
        self.assertIn("0.5 m/s from 0 s, then 0.8 m/s from 4 s", entry["caption"])

    def test_malformed_experiment_names_the_file(self):
        doc = make_speed_command()
        del doc["runs"]["rhc_pinned_impact_nopush"]["pieces"][1]["step_speeds_mps"]
        with self.assertRaises(files.InputError) as raised:
            self.draw(doc)
        self.assertIn(self.path, str(raised.exception))
        doc = make_speed_command()
        doc["runs"]["rhc_pinned_impact_nopush"]["pieces"][1]["step_end_times_s"].pop()
        with self.assertRaises(files.InputError) as raised:
            self.draw(doc)
        self.assertIn("differ in length", str(raised.exception))
        self.assertFalse(os.path.exists(os.path.join(self.folder, "speed_command.png")))


class CommittedGaitLibraryTest(unittest.TestCase):
    """data/gait_library (tools/experiments/gait_library.py): its index agrees
    with its gait files, every gait is the experiments' problem at its speed
    and passes the physical checks its header records."""

    def test_index_agrees_with_the_gait_files(self):
        rows = library.read_index(GAIT_LIBRARY)
        speeds = [r["vd_mps"] for r in rows]
        self.assertEqual(speeds, [round(0.3 + 0.05 * k, 2) for k in range(15)])
        with open(os.path.join(GAIT_LIBRARY, library.INDEX_FILE)) as f:
            self.assertIn("# flagfile: data/experiment_gait.flags\n", f.read())
        for r in rows:
            with self.subTest(vd=r["vd_mps"]):
                header, columns = files.read_gait(r["path"])
                self.assertEqual(r["file"], f"gait_vd{r['vd_mps']:.2f}.csv")
                self.assertEqual(float(header["vd"]), r["vd_mps"])
                self.assertEqual(float(header["T"]), r["T_s"])
                self.assertEqual(float(header["step_length"]), r["step_length_m"])
                self.assertEqual(float(header["cost"]), r["J1"])
                self.assertEqual(library.gait_costs(header, columns),
                                 (r["sum_sq_torque_per_step"], r["cot_torque_per_m"],
                                  r["cot_mech"]))
                self.assertEqual(header["clearance_on_interpolant"], "1")
                self.assertGreater(float(header["min_swing_foot_interpolant_m"]), 0.0)
                self.assertLessEqual(float(header["touchdown_vy_mps"]), -0.2 + 1e-8)
                self.assertLessEqual(float(header["dynamics_defect_nm"]), 1e-6)
                self.assertLessEqual(float(header["periodicity_error"]), 1e-8)
                # Table 2's qf fixes the step length: T = step length / mean speed.
                self.assertAlmostEqual(r["step_length_m"], rows[0]["step_length_m"], places=15)

    def test_costs_on_a_known_gait(self):
        header = {"N": "2", "T": "2.0", "step_length": "0.5"}
        columns = {f"{s}{i}": [0.0, 0.0, 0.0] for s in ("u", "qd") for i in files.JOINTS}
        columns["u2"] = [1.0, 2.0, 3.0]
        columns["qd2"] = [1.0, -1.0, 1.0]
        sum_sq, per_m, mech = library.gait_costs(header, columns)
        self.assertAlmostEqual(sum_sq, 0.5 * 1 + 4 + 0.5 * 9)   # dt = 1, trapezoid
        self.assertAlmostEqual(per_m, sum_sq / 0.5)
        self.assertAlmostEqual(mech, (0.5 * 1 + 2 + 0.5 * 3) / (library.TOTAL_MASS_KG * 9.81
                                                                  * 0.5))


class GaitLibraryScriptTest(unittest.TestCase):
    """tools/experiments/gait_library.py: a bad flag is one line naming it,
    exit 2, and the output folder is not created."""

    def test_bad_flags(self):
        script = os.path.join(TOOLS, "experiments", "gait_library.py")
        with tempfile.TemporaryDirectory() as folder:
            out = os.path.join(folder, "library")
            for flag, fragment in (("--vd_min=0", "--vd_min: must be in (0, 5]"),
                                   ("--vd_step=0.033", "--vd_step: must have at most two"),
                                   ("--vd_max=0.2", "--vd_max: must be >= --vd_min"),
                                   ("--flagfile=no_such.flags", "--flagfile: no_such.flags"),
                                   ("--warm_rho_scale=nan", "--warm_rho_scale: must be"),
                                   ("--build_dir=" + folder, "--build_dir: "),
                                   ("--no_such_flag=1", "unrecognized arguments")):
                with self.subTest(flag=flag):
                    done = subprocess.run([sys.executable, script, flag, f"--out_dir={out}"],
                                          capture_output=True, text=True)
                    self.assertEqual(done.returncode, 2, done.stderr)
                    self.assertEqual(len(done.stderr.strip().splitlines()), 1, done.stderr)
                    self.assertIn(fragment, done.stderr)
                    self.assertEqual(done.stdout, "")
                    self.assertFalse(os.path.exists(out))


class LimitSearchTest(unittest.TestCase):
    SEARCH = protocol.SearchRange(lo=0.0, hi=60.0, step=5.0, tolerance=0.5)

    @staticmethod
    def serial_map(function, items):
        return [function(x) for x in items]

    def search(self, survives_at):
        def survives(value):
            ok = survives_at(value)
            return ok, {"fell": not ok, "fall_reason": None if ok else "slip"}
        return limits.find_limit(survives, self.SEARCH, self.serial_map)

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
        p = kinematics.joint_positions(q)
        for ours, theirs in ((p["hip"], model["hip"]), (p["swing_foot"], model["swing_foot"])):
            for a, b in zip(ours, theirs):
                self.assertAlmostEqual(a, b, places=12)

    def test_relative_from_absolute(self):
        theta = [0.32, 0.25, 0.09, -0.32, -0.25]
        q = kinematics.relative_from_absolute(theta)
        total = 0.0
        for t, angle in zip(theta, q):
            total += angle
            self.assertAlmostEqual(total, t, places=15)


def cc_on_the_orbit_of(e0, r):
    """tests/rhc_closed_loop_test.cc's ExpectOnTheOrbitOf, restated line by
    line: ASSERT_GE(e0.impacts.size(), 3u); ASSERT_GE(r.impacts.size(), 2u);
    for k over r's last two impacts, nearest = min over j of E0's last three
    |r[k] - e0[j]| (starting at infinity); EXPECT_LT(nearest, 1e-2)."""
    if len(e0) < 3 or len(r) < 2:
        return False
    ok = True
    for k in range(len(r) - 2, len(r)):
        nearest = math.inf
        for j in range(len(e0) - 3, len(e0)):
            nearest = min(nearest, abs(r[k] - e0[j]))
        ok = ok and nearest < 1e-2
    return ok


class OrbitRuleTest(unittest.TestCase):
    E0 = [0.90, 1.20, 1.344, 1.357, 1.331]

    def test_same_verdicts_as_the_closed_loop_test(self):
        sequences = [
            self.E0,                                   # E0 itself: on its orbit
            [2.0, 1.5, 1.35, 1.34],                    # both near E0's last three
            [2.0, 1.5, 1.35, 1.40],                    # the last one off
            [2.0, 1.40, 1.35],                         # the one before the last off
            [1.3, 1.341],                              # just two impacts, both near
            [1.35],                                    # one impact: not enough
            [],
            [1.0, 1.321, 1.367 - 1e-9],                # just inside the 1e-2
            [1.0, 1.321, 1.367],                       # exactly 1e-2 away (strict <)
            [1.0, 1.344 + 0.5, 1.344],                 # the earlier impacts do not count
            [1.2, 0.9],                                # near E0's early impacts only
        ]
        for r in sequences:
            with self.subTest(r=r):
                self.assertEqual(protocol.on_e0_orbit(self.E0, r),
                                 cc_on_the_orbit_of(self.E0, r))
        self.assertTrue(protocol.on_e0_orbit(self.E0, self.E0))
        self.assertFalse(protocol.on_e0_orbit(self.E0, [2.0, 1.5, 1.35, 1.40]))

    def test_short_e0(self):
        for e0 in ([], [1.3], [1.3, 1.3]):
            self.assertEqual(protocol.on_e0_orbit(e0, [1.3, 1.3]),
                             cc_on_the_orbit_of(e0, [1.3, 1.3]))
            self.assertFalse(protocol.on_e0_orbit(e0, [1.3, 1.3]))

    def test_a_non_finite_error_is_off_the_orbit(self):
        self.assertFalse(protocol.on_e0_orbit(self.E0, [1.35, None]))


if __name__ == "__main__":
    unittest.main()
