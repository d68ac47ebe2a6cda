"""The report's speed command section (tools/experiments/make_report.py
--speed_command), from tools/experiments/speed_command.py's JSON
(docs/conventions.md §8, "The speed command experiment"): per run the mean
speed of the 2 s windows after each change of the command, the time to
within ±5 % of it, falls, and the RHC's solve times.  Every number comes from
the JSON."""
from biped_experiments.markdown import g4, table


def speed_cell(value, command):
    if value is None:
        return "—"
    return f"{value:.3f} ({100 * (value - command) / command:+.1f} %)"


def reach_cell(piece, limit):
    reach = piece["reach_time_s"].num_or_none()
    if reach is None:
        return "not reached"
    return f"**{reach:.2f}**" if reach <= limit else f"{reach:.2f} (> {limit:g})"


def fall_cell(run):
    if not run["fell"].boolean():
        return "no"
    return f"{run['fall_reason'].string()} at {run['fall_time_s'].num():.2f} s"


def push_text(run):
    t = run["push_time_s"].num_or_none()
    return "—" if t is None else f"{run['push_ns'].num():g} N·s at {t:g} s"


def steady_speeds(piece):
    """The last two steps' mean speeds of a piece (the settled walk)."""
    speeds = piece["step_speeds_mps"].numbers()
    return speeds[-2:]


# The figure's file in the manifest (plot_report.py draws it).
FIGURE_FILE = "speed_command.png"


def speed_command_section(doc, manifest=None):
    """The section's Markdown; doc is the experiment's JSON (a results.Node),
    manifest the figures' (figures.json, a results.Node) or None."""
    command = [pair.numbers() for pair in doc["speed_command"].items()]
    limit = doc["reach_limit_s"].num()
    tolerance = doc["tolerance"].num()
    window = doc["window_s"].num()
    runs = doc["runs"].mapping()
    changes = command[1:]
    header = ["setting", "contact", "switch", "push", "fall"]
    for t, v in changes:
        header += [f"{v:g} m/s from {t:g} s: mean speed, first {window:g} s",
                   f"next {window:g} s", f"time to ±{100 * tolerance:g} % (s)"]
    rows = []
    for name, run in runs.items():
        row = [f"`{run['controller'].string()}`", run["contact"].string(),
               run["switch"].string(), push_text(run), fall_cell(run)]
        for piece in run["pieces"].items()[1:]:
            v = piece["v_mps"].num()
            means = piece["window_means_mps"].numbers_or_none()
            row += [speed_cell(means[0], v), speed_cell(means[1], v), reach_cell(piece, limit)]
        rows.append(row)
    lines = [
        "## Following a speed command", "",
        "`tools/experiments/speed_command.py` on the gait library "
        f"`{doc['gait_library'].string()}` "
        f"({g4(doc['library_speeds_mps'][0].num())} … {g4(doc['library_speeds_mps'][1].num())} "
        "m/s): `simulate --gait_library --speed_command="
        + ",".join(f"{t:g}:{v:g}" for t, v in command) +
        f"`, {doc['duration_s'].num():g} s runs. The reference is the library's gait for the "
        "commanded speed, blended between the two nearest at equal phase (state, torque and "
        "T); the RHC's Lagrangian takes the commanded vd. `switch`: the reference changes at "
        "the first impact after the command does (`impact`, the default) or at once "
        "(`immediate`). Mean speed: the hip's world x over the window. Time to "
        f"±{100 * tolerance:g} %: from the change to the first impact from which every step's "
        f"mean speed (hip x from impact to impact over the step time) is within "
        f"±{100 * tolerance:g} % of the command, up to the next change (one step late by "
        f"construction; bold when ≤ {limit:g} s). The push is 0.01 s at the hip, forward, at "
        f"the instant the command changes. {doc['simulate_runs'].num():.0f} simulations in "
        f"{doc['elapsed_s'].num():.1f} s.", "",
        table(header, rows), "",
    ]
    # The settled walk at each commanded speed, for the undisturbed runs that
    # do not fall.
    settled = []
    for name, run in runs.items():
        if run["push_time_s"].num_or_none() is not None or run["fell"].boolean():
            continue
        parts = []
        for piece in run["pieces"].items():
            speeds = steady_speeds(piece)
            if speeds:
                v = piece["v_mps"].num()
                error = 100 * (speeds[-1] - v) / v
                parts.append(f"{v:g} → {speeds[-1]:.3f} m/s ({error:+.1f} %)")
        settled.append(f"`{run['controller'].string()}` {run['contact'].string()} "
                       f"{run['switch'].string()}: " + ", ".join(parts))
    if settled:
        lines += ["The last step of each piece (its mean speed against the command), in the "
                  "undisturbed runs that do not fall: " + "; ".join(settled) + ".", ""]
    held = []
    for name, run in doc["constant"].mapping().items():
        v = run["v_mps"].num()
        text = (fall_cell(run) if run["fell"].boolean() else
                speed_cell(run["mean_speed_last_2s"].num(), v))
        held.append(f"`{run['controller'].string()}` at {v:g}: {text}")
    if held:
        lines += ["Without a change: each setting started on the gait of one commanded speed "
                  f"with that speed held ({doc['duration_s'].num():g} s, pinned foot), the mean "
                  "speed of its last 2 s: " + "; ".join(held) + ".", ""]
    solve = {}
    for run in runs.values():
        label = run["controller"].string()
        if label.startswith("rhc"):
            s = run["solve_us"]
            solve.setdefault(label, []).append((s["median"].num(), s["p99"].num()))
    if solve:
        lines += ["RHC solve times with the library's reference (per run, µs): " + "; ".join(
            f"`{label}` median {min(m for m, _ in v):.1f} … {max(m for m, _ in v):.1f}, p99 "
            f"{min(p for _, p in v):.0f} … {max(p for _, p in v):.0f}"
            for label, v in solve.items()) + ".", ""]
    if manifest is not None and any(e["file"].string() == FIGURE_FILE
                                    for e in manifest["figures"].items()):
        lines += [f"Figure: `figures/{FIGURE_FILE}` (each step's mean speed against the "
                  "command, pinned foot, without and with the push at the first change).", ""]
    return "\n".join(lines)
