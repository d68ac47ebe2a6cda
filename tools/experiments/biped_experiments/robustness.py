"""The robustness analysis of a controller setting (docs/conventions.md §8,
"The robustness analysis"): over the whole step, not the paper's one push.

  push map   for `phases` phases of one step (E0's step from its second
             impact to its third) and both directions, the largest impulse
             survived: limits.find_limit's scan (fine up to push_fine_max_ns,
             coarse above: limits.TwoStepRange) then bisection (the report's
             limits at 2.21 s, at every phase), non-monotonic cases noted;
  torso      the torso mass/inertia scale's lower and upper limits (the same
             search, down from 1 and up from 1);
  basin      a slice of the basin of attraction: starts from rest leaning
             forward by q1 = lean with the ankle turning at qd1 (every other
             joint 0), on a grid; each cell walks, stands or falls;
  Floquet    E0's fixed point of the stride map (post-impact state to the
             next post-impact state, one simulate run each from
             --start=state), its Jacobian by central differences, and the
             eigenvalues transverse to the impact surface (below).

Every search, the Floquet analysis and every basin row is one task of a
runner backend (runner.DaskMap: a LocalCluster or a cluster); robustness_task
is the one function the tasks call.

Floquet.  The stride map P takes the post-impact state x+ (10 numbers:
q1..q5, qd1..qd5, left leg in stance, the controller's clock restarting at
the impact) to the next post-impact state.  Its image lies on the impact
surface S = {swing foot height h(q) = 0}: a start off S (or shifted along
the flow, in time) lands on S all the same, so the full 10 x 10 Jacobian J
has a zero eigenvalue for the direction normal to S (the phase/time
direction of the section) and the other nine are those of J restricted to
S's tangent space.  With B an orthonormal basis of that tangent space (the
complement of n = (grad h, 0)), the transverse multipliers are the
eigenvalues of B' J B; `off_surface` = max |n' J e_i| checks that the images
do lie on S.  The fixed point is found by iterating P from E0's last
post-impact state (P contracts where the gait is stable) until
||P(x) - x||inf < FIXED_POINT_TOLERANCE; J is taken with a state step
`fd_step` and again with 10 x fd_step, and the largest |lambda| of both is
recorded (their difference says whether the step is in the range where the
differences are neither truncation nor noise).
"""
import dataclasses
import math
import os
import time

from biped_experiments import files, kinematics, protocol
from biped_experiments.limits import TwoStepRange, search_task, step_push_times
from biped_experiments.runner import (ExperimentError, SerialMap, SimulationRunner,
                                      run_command)

DIRECTIONS = {"forward": 1.0, "backward": -1.0}
# A walking start: no fall in the run and at least this many impacts.
BASIN_WALK_STEPS = 3
FIXED_POINT_TOLERANCE = 1e-9
FIXED_POINT_MAX_ITERATIONS = 60
# One stride's run lasts this many of E0's step periods (it ends after the
# first impact is recorded).
STRIDE_RUN_PERIODS = 1.5
BRIEF = ("fell", "fall_reason", "fall_time", "steps")


PARTS = ("push", "torso", "basin", "floquet")


@dataclasses.dataclass(frozen=True)
class Grid:
    """What the analysis computes, and how finely."""
    phases: int = 20                 # push phases over one step
    push_max_ns: float = 120.0       # the push scan's top
    push_step_ns: float = 10.0       # the push scan's step above push_fine_max_ns ...
    push_fine_max_ns: float = 10.0   # ... and up to it
    push_fine_step_ns: float = 1.0
    resolution_ns: float = 0.5       # bisection of the push limit, N*s
    torso_max: float = 3.0           # the torso scan's top (scale)
    torso_min: float = 0.1           # ... and bottom
    torso_step: float = 0.1
    torso_resolution: float = 0.01
    basin_lean: int = 5              # basin grid: forward leans 0 ... basin_lean_max_rad
    basin_rate: int = 5              # ... by ankle rates 0 ... basin_rate_max_rad_s
    basin_lean_max_rad: float = 0.2
    basin_rate_max_rad_s: float = 1.0
    fd_step: float = 1e-6            # the Floquet Jacobian's state step
    duration_s: float = protocol.DURATION_S
    contact: str = "pinned"
    parts: tuple = PARTS             # which of PARTS to compute

    def push_range(self):
        return TwoStepRange(lo=0.0, hi=self.push_max_ns, step=self.push_step_ns,
                            tolerance=self.resolution_ns, fine_hi=self.push_fine_max_ns,
                            fine_step=self.push_fine_step_ns)

    def torso_ranges(self):
        """(lower, upper): searches of v >= 0 for scale 1 - v and 1 + v, each
        scan's top the last step within [torso_min, torso_max]."""
        def search(span):
            top = self.torso_step * math.floor(span / self.torso_step + 1e-9)
            return protocol.SearchRange(lo=0.0, hi=round(top, 10), step=self.torso_step,
                                        tolerance=self.torso_resolution)
        return search(1.0 - self.torso_min), search(self.torso_max - 1.0)

    def basin_axes(self):
        def axis(count, top):
            return [top * k / (count - 1) if count > 1 else 0.0 for k in range(count)]
        return axis(self.basin_lean, self.basin_lean_max_rad), \
            axis(self.basin_rate, self.basin_rate_max_rad_s)


def state_flags(x):
    return {"start": "state", "q0": ",".join(repr(float(v)) for v in x[:5]),
            "qd0": ",".join(repr(float(v)) for v in x[5:])}


# --- The tasks (on a worker) ------------------------------------------------------------

def _stride(runner, flags, x, duration_s):
    """P(x): the first post-impact state of a run from x, and its time."""
    summary = runner.run("stride", dict(flags, duration_s=duration_s, **state_flags(x)))
    if not summary["post_impact_states"]:
        raise ExperimentError(f"no impact within {duration_s:g} s from the state "
                              f"(fell: {summary['fell']}, {summary['fall_reason']})")
    return summary["post_impact_states"][0], summary["impact_times"][0]


def impact_surface_normal(q):
    """The unit normal n (10 numbers) of the impact surface h(q) = 0 (the
    swing foot's height) at q, by central differences of the kinematics
    (step 1e-7: the kinematics are smooth, the error ~1e-14)."""
    grad = []
    for i in range(5):
        up, down = list(q), list(q)
        up[i] += 1e-7
        down[i] -= 1e-7
        grad.append((kinematics.joint_positions(up)["swing_foot"][1]
                     - kinematics.joint_positions(down)["swing_foot"][1]) / 2e-7)
    norm = math.sqrt(sum(g * g for g in grad))
    return [g / norm for g in grad] + [0.0] * 5


def _jacobian(runner, flags, x, h, duration_s):
    import numpy as np
    jac = np.zeros((10, 10))
    for i in range(10):
        up, down = list(x), list(x)
        up[i] += h
        down[i] -= h
        jac[:, i] = (np.array(_stride(runner, flags, up, duration_s)[0])
                     - np.array(_stride(runner, flags, down, duration_s)[0])) / (2 * h)
    return jac


def transverse_multipliers(jac, normal):
    """Eigenvalues of the Jacobian restricted to the impact surface's tangent
    space (module docstring): sorted by |lambda|, largest first."""
    import numpy as np
    n = np.array(normal).reshape(10, 1)
    # The orthonormal complement of n: the last nine left singular vectors.
    basis = np.linalg.svd(n, full_matrices=True)[0][:, 1:]
    values = np.linalg.eigvals(basis.T @ jac @ basis)
    return sorted(values, key=lambda v: -abs(v)), float(np.max(np.abs(n.T @ jac)))


def floquet_task(spec):
    """The Floquet analysis of one setting (module docstring).  spec:
    {"simulate", "gait", "flags", "x0" (E0's last post-impact state),
    "stride_run_s", "fd_step"}."""
    import numpy as np
    try:
        runner = SimulationRunner(spec["simulate"], spec["gait"], None, SerialMap(),
                                  base_flags={})
        flags, duration = spec["flags"], spec["stride_run_s"]
        x = list(spec["x0"])
        residuals = []
        for _ in range(FIXED_POINT_MAX_ITERATIONS):
            y, stride_time = _stride(runner, flags, x, duration)
            residuals.append(max(abs(a - b) for a, b in zip(x, y)))
            x = y
            if residuals[-1] < FIXED_POINT_TOLERANCE:
                break
        result = {"fixed_point": x, "stride_time_s": stride_time,
                  "fixed_point_iterations": len(residuals),
                  "fixed_point_residuals": residuals,
                  "fixed_point_residual": residuals[-1],
                  "converged": residuals[-1] < FIXED_POINT_TOLERANCE}
        normal = impact_surface_normal(x[:5])
        checks = []
        for h in (spec["fd_step"], 10 * spec["fd_step"]):
            jac = _jacobian(runner, flags, x, h, duration)
            values, off_surface = transverse_multipliers(jac, normal)
            full = sorted(np.linalg.eigvals(jac), key=lambda v: abs(v))
            checks.append({"fd_step": h, "jacobian": jac.tolist(),
                           "multipliers": [[float(v.real), float(v.imag)] for v in values],
                           "moduli": [float(abs(v)) for v in values],
                           "largest_modulus": float(abs(values[0])),
                           "dropped_eigenvalue_modulus": float(abs(full[0])),
                           "off_surface": off_surface})
        main, coarse = checks
        result.update(main)
        result["step_check"] = {
            "fd_step": coarse["fd_step"], "largest_modulus": coarse["largest_modulus"],
            "difference": abs(coarse["largest_modulus"] - main["largest_modulus"])}
        result["runs"] = runner.count
        return result
    except ExperimentError as e:
        return {"error": str(e)}


def basin_task(spec):
    """One row of the basin slice: spec {"simulate", "gait", "flags", "lean",
    "rates"}; returns {"cells": [brief + "outcome"]}."""
    cells = []
    for rate in spec["rates"]:
        args = SimulationRunner(spec["simulate"], spec["gait"], None, SerialMap(),
                                base_flags={}).command(
            "basin", dict(spec["flags"], start="state",
                          q0=f"{spec['lean']!r},0,0,0,0", qd0=f"{rate!r},0,0,0,0"))
        code, out, err = run_command(args)
        try:
            summary = SimulationRunner._summary("basin", args, code, out, err)
        except ExperimentError as e:
            return {"error": str(e)}
        brief = {k: summary.get(k) for k in BRIEF}
        brief["outcome"] = ("falls" if summary["fell"] else
                            "walks" if summary["steps"] >= BASIN_WALK_STEPS else "stands")
        cells.append(brief)
    return {"cells": cells}


TASKS = {"search": search_task, "floquet": floquet_task, "basin": basin_task}


def robustness_task(spec):
    """The one function every task of the analysis calls."""
    return TASKS[spec["kind"]](spec)


# --- The analysis (on the client) ---------------------------------------------------------

@dataclasses.dataclass(frozen=True)
class Setting:
    label: str
    flags: dict
    description: str = ""


def protocol_settings():
    """Every controller setting of protocol.CONTROLLERS."""
    return [Setting(label, dict(c.flags), c.description)
            for label, c in protocol.CONTROLLERS.items()]


def _brief_limit(result):
    """A search's result as the analysis keeps it (no scan/bisection runs'
    briefs when kept short)."""
    keep = ("range", "limit", "first_fall", "largest_survived", "non_monotonic_survivals",
            "note", "runs", "scan", "bisection", "error")
    return {k: result[k] for k in keep if k in result}


def analyse(backend, simulate, gait, settings, grid, progress=None):
    """The analysis of every setting; returns the JSON document's "results"
    ({label: ...}) and how many simulations it made.  progress(total), when
    given, returns the callback of the tasks' map (e.g. a progress bar)."""
    runner = SimulationRunner(simulate, gait, None, backend, base_flags={})
    base = {label: dict(s.flags, contact=grid.contact, duration_s=grid.duration_s)
            for label, s in ((s.label, s) for s in settings)}
    e0 = runner.run_many({label: base[label] for label in base})
    runs = len(base)
    results, tasks = {}, []
    for s in settings:
        summary = e0[s.label]
        entry = {"flags": s.flags, "description": s.description,
                 "e0": {k: summary.get(k) for k in ("fell", "fall_reason", "fall_time", "steps",
                                                   "impact_times")}}
        results[s.label] = entry
        push_times = None if summary["fell"] else step_push_times(summary["impact_times"],
                                                                  grid.phases)
        common = {"simulate": simulate, "gait": gait}
        if push_times is None:
            entry["note"] = (f"falls undisturbed ({summary['fall_reason']} at "
                             f"{summary['fall_time']:.3f} s)" if summary["fell"] else
                             f"too few impacts undisturbed ({summary['steps']})")
        else:
            entry["push_step"] = {"start_s": summary["impact_times"][1],
                                  "end_s": summary["impact_times"][2]}
            entry["push_map"] = [{"phase": k / grid.phases, "time_s": t}
                                 for k, t in enumerate(push_times)]
            for k, t in enumerate(push_times if "push" in grid.parts else []):
                for direction, sign in DIRECTIONS.items():
                    tasks.append(((s.label, "push", k, direction), dict(
                        common, kind="search", quantity="impulse_ns", origin=0.0, sign=sign,
                        flags=dict(base[s.label], impulse_time_s=t),
                        range=dataclasses.asdict(grid.push_range()))))
            for side, sign, search in zip(("lower", "upper"), (-1.0, 1.0),
                                          grid.torso_ranges() if "torso" in grid.parts else ()):
                tasks.append(((s.label, "torso", side), dict(
                    common, kind="search", quantity="torso_mass_scale", origin=1.0, sign=sign,
                    flags=base[s.label], range=dataclasses.asdict(search))))
            period = summary["impact_times"][2] - summary["impact_times"][1]
            if "floquet" in grid.parts:
                tasks.append(((s.label, "floquet"), dict(
                    common, kind="floquet", flags=dict(base[s.label]),
                    x0=summary["post_impact_states"][-1],
                    stride_run_s=round(STRIDE_RUN_PERIODS * period, 6),
                    fd_step=grid.fd_step)))
        if "basin" not in grid.parts:
            continue
        leans, rates = grid.basin_axes()
        entry["basin"] = {"lean_rad": leans, "ankle_rate_rad_s": rates,
                          "walk_steps": BASIN_WALK_STEPS, "cells": [None] * len(leans)}
        for i, lean in enumerate(leans):
            tasks.append(((s.label, "basin", i), dict(
                common, kind="basin", flags=dict(base[s.label]), lean=lean, rates=rates)))
    done = backend.map(robustness_task, [spec for _, spec in tasks],
                       progress=progress(len(tasks)) if progress else None)
    for (key, spec), result in zip(tasks, done):
        if "error" in result:
            raise ExperimentError(f"{key[0]} {' '.join(map(str, key[1:]))}: {result['error']}")
        entry = results[key[0]]
        if key[1] == "push":
            entry["push_map"][key[2]][key[3]] = _brief_limit(result)
            runs += result["runs"]
        elif key[1] == "torso":
            kept = _brief_limit(result)
            sign = spec["sign"]
            for field in ("limit", "first_fall", "largest_survived"):
                if kept.get(field) is not None:
                    kept[f"{field}_scale"] = round(1.0 + sign * kept[field], 12)
            entry.setdefault("torso", {})[key[2]] = kept
            runs += result["runs"]
        elif key[1] == "floquet":
            entry["floquet"] = result
            runs += result["runs"]
        else:
            entry["basin"]["cells"][key[2]] = result["cells"]
            runs += len(result["cells"])
    for entry in results.values():
        entry["summary"] = summarize(entry)
    return results, runs


def summarize(entry):
    """The report's row of one setting: the push limits' minimum over the
    phases (forward, backward; None: falls at the scan's low end somewhere,
    or undisturbed), the torso range and the largest |lambda|."""
    row = {"push_min_forward_ns": None, "push_min_backward_ns": None,
           "push_min_forward_phase": None, "push_min_backward_phase": None,
           "push_min_forward_first_fall_ns": None, "push_min_backward_first_fall_ns": None,
           "push_capped_forward": None, "push_capped_backward": None,
           "torso_lower_scale": None, "torso_upper_scale": None, "largest_multiplier": None,
           "non_monotonic_phases": []}
    if "push_map" not in entry:
        return row
    for direction in DIRECTIONS if "forward" in entry["push_map"][0] else ():
        values = []
        for point in entry["push_map"]:
            limit = point[direction]
            if limit.get("non_monotonic_survivals"):
                row["non_monotonic_phases"].append([direction, point["phase"]])
            # Survived the whole scan: the limit is at least the scan's top.
            values.append((limit["limit"] if limit["limit"] is not None else
                           (0.0 if limit.get("first_fall") is not None else math.inf),
                           point["phase"]))
        lowest = min(values)
        row[f"push_min_{direction}_ns"] = None if math.isinf(lowest[0]) else lowest[0]
        row[f"push_min_{direction}_phase"] = lowest[1]
        at_lowest = entry["push_map"][[p for _, p in values].index(lowest[1])][direction]
        row[f"push_min_{direction}_first_fall_ns"] = at_lowest.get("first_fall")
        row[f"push_capped_{direction}"] = sum(math.isinf(v) for v, _ in values)
    torso = entry.get("torso", {})
    for side, sign in (("lower", -1.0), ("upper", 1.0)):
        search = torso.get(side)
        if search is None:
            continue
        # Survived the whole scan: the limit is at least the scan's end.
        capped = search["limit"] is None and search.get("first_fall") is None
        row[f"torso_{side}_capped"] = capped
        row[f"torso_{side}_scale"] = (round(1.0 + sign * search["range"]["hi"], 12) if capped
                                      else search.get("limit_scale"))
    floquet = entry.get("floquet")
    if floquet and "largest_modulus" in floquet:
        row["largest_multiplier"] = floquet["largest_modulus"]
    return row


def file_sha256(path):
    import hashlib
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


def document(results, runs, grid, settings, simulate, gait, source, backend_info, elapsed_s):
    """The JSON document (docs/conventions.md §8)."""
    return {
        "generated_by": "tools/experiments/robustness.py",
        "simulate": simulate, "simulate_sha256": file_sha256(simulate),
        "source_version": source, "gait": gait,
        "grid": dataclasses.asdict(grid),
        "push_range": dataclasses.asdict(grid.push_range()),
        "torso_ranges": dict(zip(("lower", "upper"),
                                 map(dataclasses.asdict, grid.torso_ranges()))),
        "paper_marks_ns": {"push": protocol.PUSH_NS, "pd_comparison": protocol.PD_COMPARISON_PUSH_NS},
        "settings": [dataclasses.asdict(s) for s in settings],
        "results": results, "simulate_runs": runs, "backend": backend_info,
        "elapsed_s": elapsed_s,
    }


def run_analysis(backend, simulate, gait, settings, grid, source, backend_info, progress=None):
    started = time.monotonic()
    results, runs = analyse(backend, simulate, gait, settings, grid, progress)
    return document(results, runs, grid, settings, simulate, gait, source, backend_info,
                    time.monotonic() - started)


# --- The figure --------------------------------------------------------------------------

def draw_push_map(doc, path):
    """Limit vs phase, forward (solid) and backward (dashed), one colour per
    setting, the paper's 40 and 17 N*s marked; a limit past the scan's top
    is drawn at the top with an open marker."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    top = doc["push_range"]["hi"]
    fig, ax = plt.subplots(figsize=(7.5, 4.2))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    drawn = 0
    for k, (label, entry) in enumerate(doc["results"].items()):
        if not entry.get("push_map") or "forward" not in entry["push_map"][0]:
            continue  # falls undisturbed, or the push part was not run
        colour = colours[k % len(colours)]
        phases = [p["phase"] for p in entry["push_map"]]
        for direction, style in (("forward", "-"), ("backward", "--")):
            values, capped = [], []
            for p in entry["push_map"]:
                limit = p[direction]
                if limit["limit"] is not None:
                    values.append(limit["limit"])
                elif limit.get("first_fall") is not None:
                    values.append(0.0)
                else:
                    values.append(top)
                    capped.append((p["phase"], top))
            ax.plot(phases, values, style, marker="o", ms=3, color=colour,
                    label=f"{label} {direction}")
            if capped:
                ax.plot(*zip(*capped), "o", mfc="none", ms=7, color=colour)
            drawn += 1
    for value, text in ((doc["paper_marks_ns"]["push"], "paper's 40 N·s (§4.1)"),
                        (doc["paper_marks_ns"]["pd_comparison"], "paper's 17 N·s (§4.4)")):
        ax.axhline(value, color="0.4", lw=0.8, ls=":")
        ax.text(1.0, value, " " + text, va="center", fontsize=7, color="0.3",
                transform=ax.get_yaxis_transform())
    ax.set_xlabel("push start, phase of the step from E0's second impact")
    ax.set_ylabel("largest impulse survived (N·s)")
    ax.set_xlim(0, 1)
    ax.set_ylim(0, top * 1.05)
    ax.set_title(f"Push map (pinned foot, {doc['grid']['duration_s']:g} s runs; "
                 f"{doc['grid']['phases']} phases; resolution {doc['grid']['resolution_ns']:g} "
                 f"N·s; open: >= {top:g})", fontsize=9)
    if drawn:
        ax.legend(fontsize=7, ncol=2, loc="upper left")
    fig.tight_layout()
    try:
        files.save_figure_atomically(fig, path, 120)
    finally:
        plt.close(fig)
