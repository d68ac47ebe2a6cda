"""The robustness searches of the experiments: the largest disturbance a
controller survives, by a coarse scan of a protocol.SearchRange then
bisection, with survival above a fall (non-monotonic) noted.

  result = find_limit(survives, protocol.LIMIT_RANGES["impulse_ns"], parallel_map)

survives(value) -> (bool, brief) runs one simulation; parallel_map(function,
items) runs a scan's values (and the bisections) at once, e.g.
runner.thread_map.  Used by experiments.py's limits, by pd_study.py and by
the robustness analysis (biped_experiments/robustness.py), which runs a whole
search as one task on a worker (search_task) and searches the push over the
phases of one step (step_push_times) and in both directions (a search's
`origin` and `sign`: the simulated value is origin + sign * v for the
searched v >= 0).
"""
import dataclasses
import math

# Names, not the module (runner.py says why).
from biped_experiments.protocol import SearchRange
from biped_experiments.runner import ExperimentError, SerialMap, SimulationRunner

# What a search keeps of each scan and bisection run (a simulate summary's
# fields).
BRIEF_FIELDS = ("fell", "fall_reason", "fall_time", "steps", "sum_sq_torque")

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


@dataclasses.dataclass(frozen=True)
class TwoStepRange:
    """A search whose scan is fine near lo and coarse above: lo, lo +
    fine_step, ..., fine_hi, then fine_hi + step, ... up to hi (and hi), then
    bisection to tolerance like protocol.SearchRange.  A controller whose
    limit is a few N*s and falls between two coarse values (the PD's pushes)
    needs the fine part; one that survives tens (the RHC's) the coarse part."""
    lo: float
    hi: float
    step: float
    tolerance: float
    fine_hi: float
    fine_step: float

    def grid(self):
        fine = int(math.floor((self.fine_hi - self.lo) / self.fine_step + 1e-9))
        coarse = int(math.floor((self.hi - self.fine_hi) / self.step + 1e-9))
        values = [self.lo + k * self.fine_step for k in range(fine + 1)]
        values += [self.fine_hi + k * self.step for k in range(1, coarse + 1)]
        return sorted({round(v, 10) for v in values + [self.fine_hi, self.hi]})


def search_range(fields):
    """The search of a task's plain "range": a TwoStepRange when it has a fine
    part, else a protocol.SearchRange."""
    return TwoStepRange(**fields) if "fine_step" in fields else SearchRange(**fields)


def serial_map(function, items):
    return SerialMap().map(function, items)


def step_push_times(impact_times, phases, step=1):
    """The push start times at phases k / phases (k = 0 ... phases - 1) of the
    step from impact `step` to impact `step + 1` (0-based: step 1 is the
    step that starts at the second impact), or None when the run has too few
    impacts."""
    if len(impact_times) < step + 2:
        return None
    start, end = impact_times[step], impact_times[step + 1]
    return [start + (end - start) * k / phases for k in range(phases)]


def search_task(spec):
    """One find_limit as one task (a worker's batch of runs, one after the
    other).  spec: plain data, {"simulate", "gait", "flags" (every simulate
    flag of the runs but the searched one), "quantity" (the searched flag),
    "origin", "sign" (the flag's value is origin + sign * v), "range"
    (protocol.SearchRange's or TwoStepRange's fields)}.  Returns find_limit's result (values v,
    not flag values) with "runs" (simulations made), or {"error": message}."""
    try:
        runner = SimulationRunner(spec["simulate"], spec["gait"], None, SerialMap(),
                                  base_flags={})
        quantity, origin, sign = spec["quantity"], spec["origin"], spec["sign"]

        def survives(value):
            flag_value = round(origin + sign * value, 12)
            summary = runner.run(f"{quantity}={flag_value:g}",
                                 dict(spec["flags"], **{quantity: flag_value}))
            return not summary["fell"], {k: summary.get(k) for k in BRIEF_FIELDS}

        result = find_limit(survives, search_range(spec["range"]), serial_map)
        # The range as given (a dataclass that travelled by value has lost
        # its fields for dataclasses.asdict).
        result["range"] = dict(spec["range"])
        result["runs"] = runner.count
        return result
    except ExperimentError as e:
        return {"error": str(e)}
