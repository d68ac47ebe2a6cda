"""The readings of §4.4's PD servo that tools/experiments/pd_study.py
measures, and how a reading is scored against the paper (issue 16).

§4.4 gives Kp = 1000 and Kd = 10 and the servo's limits ("falls down after
an impulsive perturbation of larger than 17 Newton-seconds or with a
mass/inertia error of the torso larger than +20 %"); it leaves open the
servo's rate, its torque saturation, a feedforward of the gait's torque and
what indexes the reference (include/biped/pd_controller.h).  A reading is one
choice of each (DIMENSIONS): 3 x 3 x 2 x 2 = 36 of them.

  readings()              [simulate flags of each reading]
  SEARCHES                the limit searches (protocol.SearchRange)
  score(impulse, torso)   how far a reading's limits are from the paper's
  SETTINGS                the summary fields a reading is recognized by
"""
import itertools

from biped_experiments import protocol

# Every reading runs with the paper's pinned foot (§2's model).
CONTACT = "pinned"

# The choices, each a list of simulate flags.  The limits go together: the
# RHC's |u1| <= 50 with Table 2's 500 elsewhere, Table 2's 500 on every
# joint, or no saturation at all.
DIMENSIONS = (
    ("rate", ({"pd_rate": "sampled", "control_period_s": 0.01},
              {"pd_rate": "sampled", "control_period_s": 0.001},
              {"pd_rate": "continuous"})),
    ("torque_limits", ({"pd_ankle_torque_limit_nm": 50.0, "pd_knee_hip_torque_limit_nm": 500.0},
                       {"pd_ankle_torque_limit_nm": 500.0, "pd_knee_hip_torque_limit_nm": 500.0},
                       {"pd_ankle_torque_limit_nm": "inf", "pd_knee_hip_torque_limit_nm": "inf"})),
    ("feedforward", ({"pd_feedforward": "true"}, {"pd_feedforward": "false"})),
    ("reference", ({"pd_reference": "time"}, {"pd_reference": "hip_x"})),
)
# The reference past T is not a dimension: the chosen reading is measured
# again with this instead of its own (the study's "past_end_variant").
PAST_END_VARIANT = {"pd_past_end": "extrapolate"}

# The paper's points: the limits a reading should have.
TARGETS = {"impulse_ns": protocol.PD_COMPARISON_PUSH_NS,
           "torso_mass_scale": protocol.PD_COMPARISON_TORSO_SCALE}
# A reading agrees with the paper when its score is at most this.
WITHIN = 0.25
SCORING = ("the larger of the relative errors of the impulse limit (against 17 N·s) and of the "
           "torso error (scale − 1, against +20 %)")


def _search(lo, target, steps_below, steps_above, tolerance):
    """A scan from lo in steps of (target - lo) / steps_below, up to
    steps_above steps beyond the paper's point (on the grid, so that the
    scan's run there is the cost run), then bisection to tolerance."""
    step = (target - lo) / steps_below
    return protocol.SearchRange(lo=lo, hi=target + steps_above * step, step=step,
                                tolerance=tolerance)


# Bisection to 0.25 N*s and to 0.005 in the scale (issue 16).  Survival in
# the impulse is not monotonic (the continuous PD by time: it survives up to
# 4.4 N*s, falls from 4.5 to 6.5, survives 7 to 10 and 18 N*s), so its scan
# is fine enough to find the first fall (2.125 N*s; a coarser one puts the
# limit at 10); survival in the torso scale was monotonic in every reading.
# The scans stop 25 % and 100 % above the paper's disturbance (a reading that
# survives the whole range is that far from it).
SEARCHES = {"impulse_ns": _search(0.0, TARGETS["impulse_ns"], 8, 2, 0.25),
            "torso_mass_scale": _search(1.0, TARGETS["torso_mass_scale"], 2, 2, 0.005)}

# The summary fields a reading is recognized by (docs/conventions.md §8),
# and the option a sampled servo's period is.
SETTINGS = ("pd_kp", "pd_kd", "pd_rate", "pd_ankle_torque_limit_nm",
            "pd_knee_hip_torque_limit_nm", "pd_feedforward", "pd_reference", "pd_past_end")
SETTINGS_OPTIONS = ("control_period_s",)


def readings():
    """The simulate flags of every reading, in DIMENSIONS' order."""
    choices = [options for _, options in DIMENSIONS]
    return [dict(controller="pd", contact=CONTACT, **{k: v for part in combination
                                                      for k, v in part.items()})
            for combination in itertools.product(*choices)]


def tighter_limits(flags):
    """The flags with the next tighter torque limits of DIMENSIONS, or None
    for the tightest."""
    levels = dict(DIMENSIONS)["torque_limits"]
    for k, level in enumerate(levels):
        if all(flags.get(key) == value for key, value in level.items()):
            return None if k == 0 else dict(flags, **levels[k - 1])
    raise ValueError(f"no torque limits of {DIMENSIONS} in {flags}")


def settings(summary):
    """A reading's settings as a run recorded them: its SETTINGS and
    options.SETTINGS_OPTIONS, in the summary's shape (labels.py reads it)."""
    kept = {key: summary[key] for key in SETTINGS}
    kept["options"] = {key: summary["options"][key] for key in SETTINGS_OPTIONS}
    return kept


def relative_error(quantity, limit):
    """|limit / target - 1|, of the error (scale - 1) for the torso."""
    target = TARGETS[quantity]
    if quantity == "torso_mass_scale":
        return abs((limit - 1.0) / (target - 1.0) - 1.0)
    return abs(limit / target - 1.0)


def limit_value(search):
    """The limit of a find_limit result for scoring: its limit, the top of the
    range when it survived the whole range (a lower bound), or None when it
    fell at the low end."""
    if search["limit"] is not None:
        return search["limit"]
    return search["range"]["hi"] if search["first_fall"] is None else None


def score(limits):
    """SCORING of {quantity: find_limit result}: None when a reading falls
    undisturbed."""
    errors = []
    for quantity in TARGETS:
        value = limit_value(limits[quantity])
        if value is None:
            return None
        errors.append(relative_error(quantity, value))
    return max(errors)
