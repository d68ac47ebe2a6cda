"""The protocol of the reproduction (the paper's §4): the one place that says
which simulations are run and how they are judged.

  experiments   E0-E3 and their simulate flags (EXPERIMENTS)
  controllers   the controller settings by label (CONTROLLERS): one line each
  names         case_name, run_name (the runs' files and results.json keys)
  judging       on_e0_orbit (tests/rhc_closed_loop_test.cc's rule), the speed
                criterion, lowest_swing_foot (from the gait header)
  searches      the robustness limits' ranges (SearchRange, LIMIT_RANGES)
  runs          planned_runs, runs_at_pd_limits, record (results.json's
                "protocol")

The values a run used are recorded by simulate in its summary ("options" and
the controller's rhc_... / pd_... fields); the report reads them there, not
here.
"""
import dataclasses
import math
import typing

from biped_experiments import files

# --- Files ---------------------------------------------------------------------

PAPER_GAIT_FLAGS = "data/paper_gait.flags"          # optimize_gait: the paper's gait
# The experiments' problem: the paper's with its landing stated in continuous
# time (README, "The experiments' gait"; the literal one grazes the ground).
EXPERIMENT_GAIT_FLAGS = "data/experiment_gait.flags"
WALKING_GAIT = "data/gait_vd0.5_experiment.csv"     # the closed-loop runs' reference
# The regenerated gaits: label -> (file name, optimize_gait flagfile in data/).
GAITS = {
    "literal": ("gait_vd0.5.csv", "paper_gait.flags"),
    "landing": ("gait_vd0.5_experiment.csv", "experiment_gait.flags"),
}
CLOSED_LOOP_GAIT = "landing"     # the label of the gait every simulation follows

# --- Disturbances ------------------------------------------------------------------

DURATION_S = 6.0                 # every run: 6 s (§4.4's cost window)
PUSH_TIME_S = 2.21               # §4.1: the push starts at 2.21 s ...
PUSH_NS = 40.0                   # ... 4000 N at the hip for 0.01 s
TORSO_ERROR_SCALE = 1.5          # §4.2: +50 % torso mass and inertia
PD_COMPARISON_PUSH_NS = 17.0     # §4.4: the cost comparison at 17 N*s ...
PD_COMPARISON_TORSO_SCALE = 1.2  # ... and with +20 % torso
CONTACTS = ("pinned", "unilateral")  # pinned: the paper's model; unilateral: mu = 1
# The simulate flags of every run of the protocol.
RUN_FLAGS = {"duration_s": DURATION_S, "impulse_time_s": PUSH_TIME_S}

# E0-E3 (§4.1-4.3): simulate flags of each, all from the gait unless stated.
EXPERIMENTS = {
    "E0": {},
    "E1": {"impulse_ns": PUSH_NS},
    "E2": {"impulse_ns": PUSH_NS, "torso_mass_scale": TORSO_ERROR_SCALE},
    "E3": {"start": "rest"},
}

# --- Controllers -------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class Controller:
    """One controller setting: its simulate flags, a few words for the report
    (no values: those come from what the runs record), and which parts of the
    protocol it runs."""
    flags: typing.Dict[str, object]
    description: str
    experiments: bool = False    # E0-E3 on every contact
    pd_cases: bool = False       # §4.4's PD cases (PD_CASES) on every contact


# Controllers by label.  A new setting is one line here.
CONTROLLERS = {
    "rhc": Controller({"controller": "rhc"}, "working setting", experiments=True),
    "rhc-tc10": Controller({"controller": "rhc", "rhc_horizon_s": 0.01},
                           "the working Sf with the paper's Tc", experiments=True),
    # The working setting with Sf ten times stiffer: held on the library's
    # gaits it walks within 5 % of their speed from 0.30 to 0.90 m/s, the
    # working one only up to 0.60 (README, "Following a speed command").
    "rhc-stiff": Controller({"controller": "rhc", "rhc_endpoint_scale": 100000},
                            "the working setting with a stiffer Sf", experiments=True),
    "rhc-paper": Controller({"controller": "rhc", "rhc_setting": "paper"},
                            "the paper's literal Tc and Sf", experiments=True),
    "rhc-ctg": Controller({"controller": "rhc", "rhc_setting": "cost_to_go"},
                          "the gait's cost-to-go as the endpoint",
                          experiments=True),
    # A 1 kHz servo: the PD study's best time-indexed reading (the same
    # limits as a continuous law, whose time series would not hold its
    # torque between rows; README, "The PD study").
    "pd": Controller({"controller": "pd", "control_period_s": 0.001},
                     "§4.4's servo as the PD study reads it", pd_cases=True),
}
# The two controllers the paper compares (§4.4): their limits and costs are
# set against the paper's numbers.
PAPER_RHC = "rhc"
PAPER_PD = "pd"
PAPER_LITERAL_RHC = "rhc-paper"   # the RHC as §4 states it
LIMIT_CONTROLLERS = (PAPER_RHC, PAPER_PD)


def experiment_controllers():
    return [label for label, c in CONTROLLERS.items() if c.experiments]


def pd_case_controllers():
    return [label for label, c in CONTROLLERS.items() if c.pd_cases]


# §4.4's PD runs (and the paper's RHC at the two cost-comparison points).
PD_CASES = [("impulse_ns", 0.0), ("impulse_ns", PD_COMPARISON_PUSH_NS), ("impulse_ns", 18.0),
            ("impulse_ns", PUSH_NS), ("torso_mass_scale", PD_COMPARISON_TORSO_SCALE),
            ("torso_mass_scale", 1.25), ("torso_mass_scale", TORSO_ERROR_SCALE)]
COST_COMPARISON = [("impulse_ns", PD_COMPARISON_PUSH_NS),
                   ("torso_mass_scale", PD_COMPARISON_TORSO_SCALE)]

# A diagnostic beside the protocol: E1 (pinned) with the joint-box fall check
# practically off, to tell whether E1's fall is the project's joint criterion
# (a knee bent 20 degrees backwards) or the robot's.
JOINT_CHECK_OFF_MARGIN_RAD = 10.0
JOINT_CHECK_OFF_CASE = "E1-joint-check-off"

# --- Names ---------------------------------------------------------------------------

CASE_PREFIX = {"impulse_ns": "impulse", "torso_mass_scale": "torso"}


def case_name(quantity, value):
    """'impulse17', 'torso1.2': a disturbance of one quantity."""
    return f"{CASE_PREFIX[quantity]}{value:g}"


def run_name(controller, case, contact):
    """'rhc_E1_pinned': the run's files (<name>.json, <name>.csv) and its
    key in results.json's "runs"."""
    return f"{controller}_{case}_{contact}"


def limit_run_name(controller, quantity, value, contact):
    return run_name(f"limit-{controller}", case_name(quantity, value), contact or "flags")


JOINT_CHECK_OFF_RUN = run_name(PAPER_RHC, JOINT_CHECK_OFF_CASE, "pinned")

# --- Judging a run ----------------------------------------------------------------

# "Back on E0's orbit", exactly tests/rhc_closed_loop_test.cc's
# ExpectOnTheOrbitOf: E0's own orbit wobbles from impact to impact (by ~0.013
# in the Poincare error), so a run is on it when each of its last two impacts'
# Poincare errors is within 1e-2 (strictly) of one of E0's last three.
ORBIT_TOLERANCE = 1e-2
ORBIT_RUN_IMPACTS = 2
ORBIT_E0_IMPACTS = 3
# tests/rhc_closed_loop_test.cc: the speed of the last 2 s within 5 % of the
# gait's speed vd.
SPEED_TOLERANCE = 0.05


def on_e0_orbit(e0_poincare, poincare):
    """tests/rhc_closed_loop_test.cc's rule on two runs' "poincare_error"
    lists (one per impact; null where not finite).  False where E0 has fewer
    than three impacts or the run fewer than two (the test's ASSERT_GEs)."""
    if len(e0_poincare) < ORBIT_E0_IMPACTS or len(poincare) < ORBIT_RUN_IMPACTS:
        return False
    reference = [e for e in e0_poincare[-ORBIT_E0_IMPACTS:] if e is not None]
    for pe in poincare[-ORBIT_RUN_IMPACTS:]:
        nearest = min((abs(pe - e) for e in reference), default=math.inf) \
            if pe is not None else math.inf
        if not nearest < ORBIT_TOLERANCE:
            return False
    return True


def at_gait_speed(speed, vd):
    """The speed of the last 2 s within SPEED_TOLERANCE of vd."""
    return speed is not None and abs(speed - vd) <= SPEED_TOLERANCE * vd


def lowest_swing_foot(header, where):
    """(height m, node, N) of the swing foot's lowest interior node, as
    optimize_gait writes it into the gait header (min_swing_foot_height_m,
    min_swing_foot_node; docs/conventions.md §8).  `where` names the gait in
    an InputError."""
    values = []
    for key, kind in (("min_swing_foot_height_m", float), ("min_swing_foot_node", int),
                      ("N", int)):
        if key not in header:
            raise files.InputError(f"{where}: the gait header has no '{key}' "
                                   "(regenerate the gait with optimize_gait)")
        try:
            values.append(kind(header[key]))
        except ValueError:
            raise files.InputError(f"{where}: gait header '{key}': '{header[key]}' is not "
                                   f"{'an integer' if kind is int else 'a number'}")
    return tuple(values)


# --- Robustness searches ---------------------------------------------------------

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

# --- The runs ------------------------------------------------------------------------


class PlannedRun(typing.NamedTuple):
    controller: str
    case: str
    contact: str
    flags: dict


def controller_flags(controller, contact, **disturbance):
    return dict(CONTROLLERS[controller].flags, contact=contact, **disturbance)


def planned_runs():
    """Every fixed run of the protocol: {name: PlannedRun}."""
    runs = {}

    def add(controller, case, contact, disturbance):
        runs[run_name(controller, case, contact)] = PlannedRun(
            controller, case, contact, controller_flags(controller, contact, **disturbance))

    for contact in CONTACTS:
        for controller in experiment_controllers():
            for case, flags in EXPERIMENTS.items():
                add(controller, case, contact, flags)
        for controller in pd_case_controllers():
            for quantity, value in PD_CASES:
                add(controller, case_name(quantity, value), contact, {quantity: value})
        for quantity, value in COST_COMPARISON:
            add(PAPER_RHC, case_name(quantity, value), contact, {quantity: value})
    add(PAPER_RHC, JOINT_CHECK_OFF_CASE, "pinned",
        dict(EXPERIMENTS["E1"], joint_limit_margin_rad=JOINT_CHECK_OFF_MARGIN_RAD))
    return runs


def runs_at_pd_limits(runs, limits):
    """Where the PD falls at §4.4's 17 N*s or torso x1.2, the RHC-vs-PD cost
    comparison is repeated at the largest value the PD survives (its limit).
    runs: results.json's "runs"; limits: {(controller, contact, quantity):
    search result}.  Returns {name: PlannedRun}."""
    extra = {}
    for contact in CONTACTS:
        for quantity, value in COST_COMPARISON:
            pd_run = runs[run_name(PAPER_PD, case_name(quantity, value), contact)]
            pd_limit = limits[(PAPER_PD, contact, quantity)]["limit"]
            if not pd_run["summary"]["fell"] or pd_limit is None:
                continue
            for controller in (PAPER_RHC, PAPER_PD):
                case = case_name(quantity, pd_limit)
                extra[run_name(controller, case, contact)] = PlannedRun(
                    controller, case, contact,
                    controller_flags(controller, contact, **{quantity: pd_limit}))
    return extra


def record():
    """The protocol as results.json keeps it ("protocol")."""
    return {
        "duration_s": DURATION_S, "push_time_s": PUSH_TIME_S, "push_ns": PUSH_NS,
        "torso_error_scale": TORSO_ERROR_SCALE,
        "pd_comparison_push_ns": PD_COMPARISON_PUSH_NS,
        "pd_comparison_torso_scale": PD_COMPARISON_TORSO_SCALE,
        "gait_flagfiles": {label: flags for label, (_, flags) in GAITS.items()},
        "contacts": list(CONTACTS),
        "experiments": EXPERIMENTS,
        "controllers": {label: c.flags for label, c in CONTROLLERS.items()},
        "controller_descriptions": {label: c.description for label, c in CONTROLLERS.items()},
        "experiment_controllers": experiment_controllers(),
        "pd_case_controllers": pd_case_controllers(),
        "paper_controllers": {"rhc": PAPER_RHC, "pd": PAPER_PD, "rhc_literal": PAPER_LITERAL_RHC},
        "pd_cases": [[q, v] for q, v in PD_CASES],
        "cost_comparison": [[q, v] for q, v in COST_COMPARISON],
        "limit_controllers": list(LIMIT_CONTROLLERS),
        "diagnostic_runs": [JOINT_CHECK_OFF_RUN],
        "limit_ranges": {q: dataclasses.asdict(r) for q, r in LIMIT_RANGES.items()},
        "orbit_rule": {"tolerance": ORBIT_TOLERANCE, "run_impacts": ORBIT_RUN_IMPACTS,
                       "e0_impacts": ORBIT_E0_IMPACTS},
        "speed_tolerance": SPEED_TOLERANCE,
    }
