"""The report's robustness section (tools/experiments/make_report.py), from
the robustness analysis' JSON (biped_experiments/robustness.py,
docs/conventions.md §8 "The robustness analysis"): per controller setting the
push limits' minimum over the phases of one step, forward and backward, the
torso scale's range, the largest Floquet multiplier and the basin slice, and
the push-map figure.  Every number comes from the JSON."""
from biped_experiments.markdown import g4, table
from biped_experiments.robustness import BASIN_WALK_STEPS

# The figure's file in the manifest (plot_report.py draws it).
FIGURE_FILE = "robustness_push_map.png"


def scan_text(push):
    text = ""
    if push.has("fine_step"):
        text = (f"by {g4(push['fine_step'].num())} N·s up to {g4(push['fine_hi'].num())} N·s, "
                "then ")
    return text + f"by {g4(push['step'].num())} N·s up to {g4(push['hi'].num())} N·s"


def push_cell(row, direction, top):
    value = row[f"push_min_{direction}_ns"].num_or_none()
    phase = row[f"push_min_{direction}_phase"].num_or_none()
    capped = row[f"push_capped_{direction}"].num_or_none()
    if phase is None:
        return "—"
    if value is None:
        return f"≥ {g4(top)} at every phase"
    first_fall = row[f"push_min_{direction}_first_fall_ns"].num_or_none() \
        if row.has(f"push_min_{direction}_first_fall_ns") else None
    text = f"**{g4(value)}** (phase {phase:.2f}" + (
        f", falls at {g4(first_fall)})" if first_fall is not None else ")")
    if capped:
        text += f"; ≥ {g4(top)} at {capped:.0f} phase{'s' if capped != 1 else ''}"
    return text


def torso_cell(row):
    parts = []
    for side, bound in (("lower", "≤"), ("upper", "≥")):
        value = row[f"torso_{side}_scale"].num_or_none()
        if value is None:
            return "—"
        capped = row.has(f"torso_{side}_capped") and row[f"torso_{side}_capped"].boolean()
        parts.append(f"{bound} ×{value:g}" if capped else f"×{value:.3g}")
    return " … ".join(parts)


def multiplier_cell(entry):
    if not entry.has("floquet"):
        return "—"
    floquet = entry["floquet"]
    check = floquet["step_check"]
    return (f"**{floquet['largest_modulus'].num():.4f}** (step {floquet['fd_step'].num():g}; "
            f"{check['largest_modulus'].num():.4f} at {check['fd_step'].num():g}; fixed point "
            f"to {floquet['fixed_point_residual'].num():.0e})")


def basin_cell(entry):
    if not entry.has("basin"):
        return "—"
    cells = [c for row in entry["basin"]["cells"].items() for c in row.items()]
    walks = sum(c["outcome"].string() == "walks" for c in cells)
    return f"{walks} of {len(cells)}"


def robustness_section(doc, manifest):
    """The section's Markdown; doc is the analysis' JSON (a results.Node)."""
    grid = doc["grid"]
    push = doc["push_range"]
    top = push["hi"].num()
    rows = []
    for label, entry in doc["results"].mapping().items():
        row = entry["summary"]
        name = f"`{label}`"
        if entry.has("note"):
            rows.append([name, entry["note"].string(), "—", "—", "—", basin_cell(entry)])
            continue
        rows.append([name, push_cell(row, "forward", top), push_cell(row, "backward", top),
                     torso_cell(row), multiplier_cell(entry), basin_cell(entry)])
    basin_lean = grid["basin_lean_max_rad"].num()
    basin_rate = grid["basin_rate_max_rad_s"].num()
    figure = [e for e in manifest["figures"].items() if e["file"].string() == FIGURE_FILE]
    lines = [
        "## Robustness over the whole step", "",
        f"`tools/experiments/robustness.py` (run by the main job with a coarse grid: "
        f"{grid['phases'].num():.0f} push phases, scan {scan_text(push)}, bisection to "
        f"{g4(push['tolerance'].num())} N·s; the tool's defaults are 20 phases, a scan by 1 N·s "
        "to 10 and by 10 to 120, and 0.5 N·s). Pinned foot, "
        f"{grid['duration_s'].num():g} s runs. The push (0.01 s at the hip) starts at a phase "
        "of the step from E0's second impact to its third; forward is +x. The torso range is "
        "the mass/inertia scale's lower and upper limits (scan step "
        f"{g4(grid['torso_step'].num())}, bisection to {g4(grid['torso_resolution'].num())}). "
        "The largest |λ| is the largest Floquet multiplier of the stride map at E0's fixed "
        "point (post-impact state to post-impact state, the Jacobian by central differences "
        "of one-stride `simulate --start=state` runs, transverse to the impact surface; with "
        "the step and 10× the step as a check). The basin slice starts from rest leaning "
        f"forward by q1 ∈ [0, {basin_lean:g}] rad with the ankle at q̇1 ∈ [0, {basin_rate:g}] "
        f"rad/s ({grid['basin_lean'].num():.0f} × {grid['basin_rate'].num():.0f} starts); a "
        f"start walks when it does not fall and makes ≥ {BASIN_WALK_STEPS} steps. "
        f"{doc['simulate_runs'].num():.0f} simulations in {doc['elapsed_s'].num():.1f} s.", "",
        table(["setting", "push, min over phases: forward (N·s)", "backward (N·s)",
               "torso scale range", "largest |λ|", "basin starts that walk"], rows), "",
    ]
    islands = []
    for label, entry in doc["results"].mapping().items():
        phases = [f"{d.string()} {p.num():.2f}" for d, p in
                  (pair.items() for pair in entry["summary"]["non_monotonic_phases"].items())]
        if phases:
            islands.append(f"`{label}` ({', '.join(phases)})")
    if islands:
        lines += ["Survival above a fall (the scan survives again above the first fall; the "
                  "limit is the boundary below it, the JSON has the largest value survived): "
                  + "; ".join(islands) + ".", ""]
    if figure:
        lines += [f"Figure: `figures/{FIGURE_FILE}` (limit vs phase, forward solid, backward "
                  "dashed; the paper's 40 and 17 N·s marked).", ""]
    return "\n".join(lines)
