#!/usr/bin/python3
"""Draws every figure of the reproduction report from the tools' output
(report/results.json, the runs' CSVs and the regenerated gaits), each its own
file, and writes a manifest (figures.json: file, caption) that
tools/experiments/make_report.py links.  Titles and captions name what each
run recorded (its disturbance, its flags), not typed values.

  /usr/bin/python3 tools/plotting/plot_report.py --results=report/results.json \\
      --runs_dir=build/reproduction/runs --out_dir=report/figures [--jobs=N]

Figures (the paper's numbers): Fig. 3 for the literal and the experiments'
gait; for E1, E2, E3 (RHC, pinned foot) the stick diagram every 50 ms with the
left thigh's phase portrait (Figs. 4, 6, 8) and the hip's and the centre of
mass's position relative to the stance ankle, their velocities and xcop versus
time (Figs. 5, 7: the manifest adds each one's range and velocity peaks); the RHC's
and the PD's torques at 17 N*s; an animated GIF of E1; with --robustness,
--gait_library and --speed_command also the push map, the gait library and the
speed command's step speeds; the Poincaré error at every impact of E0-E3 for
every RHC setting.  Falls are marked.
A bad flag or input: one line naming it, exit 2.
"""
import concurrent.futures
import json
import math
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import biped_plot  # noqa: E402  (puts tools/experiments on sys.path)
import plot_gait  # noqa: E402
from biped_experiments import cli, files, labels, library, protocol, robustness  # noqa: E402
from biped_experiments.results import Node  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.animation as animation  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402
import matplotlib.transforms as transforms  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

FRAME_S = plot_gait.FRAME_S  # the paper's stick diagrams: a posture every 50 ms
XCOP_REGION_M = 0.1       # §4.1: xcop stays inside [-0.1, 0.1]
XCOP_AXIS_LIMIT_M = 0.5   # xcop axes are clipped here (f1v -> 0 sends xcop far)
DPI = 110
GIF_DPI = 80
GIF_VIEW_HALF_WIDTH_M = 1.0  # the animation follows the hip
GIF_HOLD_FRAMES = 10         # frames the last posture is held at the end
PUSH_COLOR = "red"
FALL_COLOR = "black"


def paper_run(case):
    """The paper's RHC with the paper's pinned foot."""
    return protocol.run_name(protocol.PAPER_RHC, case, "pinned")


COMPARISON_CASE = protocol.case_name("impulse_ns", protocol.PD_COMPARISON_PUSH_NS)
# The figures: (file, kind, gait labels or run names, paper figure, title).  A
# run figure's title is a template completed from its runs (run_title).
POINCARE_CASES = ("E0", "E1", "E2", "E3")

FIGURE_SPECS = [
    ("fig3_gait_literal.png", "gait", ["literal"], "Fig. 3",
     "The paper's literal optimal gait"),
    ("fig3_gait_experiment.png", "gait", ["landing"], "Fig. 3",
     "The experiments' gait (the closed-loop experiments' reference; its landing in continuous time)"),
    ("e1_stick_phase.png", "stick_phase", [paper_run("E1")], "Fig. 4", "E1: {controllers}"),
    ("e1_hip_xcop.png", "hip_xcop", [paper_run("E1")], "Fig. 5", "E1: {controllers}"),
    ("e2_stick_phase.png", "stick_phase", [paper_run("E2")], "Fig. 6", "E2: {controllers}"),
    ("e2_hip_xcop.png", "hip_xcop", [paper_run("E2")], "Fig. 7", "E2: {controllers}"),
    ("e3_stick_phase.png", "stick_phase", [paper_run("E3")], "Fig. 8", "E3: {controllers}"),
    ("e3_hip_xcop.png", "hip_xcop", [paper_run("E3")], "(none)", "E3: {controllers}"),
    ("e4_torques_17ns.png", "torques",
     [paper_run(COMPARISON_CASE), protocol.run_name(protocol.PAPER_PD, COMPARISON_CASE, "pinned")],
     "§4.4", "E4: {controllers} torques"),
    ("e1_animation.gif", "animation", [paper_run("E1")], "Fig. 4", "E1 animated: {controllers}"),
    ("e0_e3_poincare.png", "poincare",
     [protocol.run_name(c, case, "pinned") for case in POINCARE_CASES
      for c in protocol.experiment_controllers()], "(none)",
     "Poincaré error to the gait at every impact, E0–E3, every RHC setting"),
]


class Run:
    """One simulation: its results.json entry and its time series."""

    def __init__(self, name, entry, runs_dir, results_path):
        self.name = name
        self.summary = entry["summary"]
        self.node = Node(self.summary, results_path, f"runs.{name}.summary")
        self.flags = entry["flags"]
        _, self.col = files.read_table(os.path.join(runs_dir, name + ".csv"),
                                       files.SIMULATION_COLUMNS)

    @property
    def push(self):
        """(start, end) of the push in s, or None."""
        options = self.summary["options"]
        if not options["impulse_ns"]:
            return None
        return options["impulse_time_s"], options["impulse_time_s"] + options[
            "impulse_duration_s"]

    def fall_text(self):
        s = self.summary
        return f"fell: {s['fall_reason']} at {s['fall_time']:.3f} s" if s["fell"] else \
            f"walked {s['duration']:g} s"

    def flags_text(self):
        return " ".join(f"--{k}={v}" for k, v in self.flags.items())


def run_title(template, runs):
    """'E1: RHC, 40 N·s push at 2.21 s, pinned foot': the template with the
    runs' controllers, then what the first run faced, as they recorded it."""
    first = runs[0].node
    controllers = " and ".join(r.summary["controller"].upper() for r in runs)
    return (f"{template.format(controllers=controllers)}, {labels.disturbance_text(first)}, "
            f"{labels.contact_text(first['options'])}")


def mark_time_events(ax, run, label=True):
    """Red line at the push (the paper's), dashed black line at a fall."""
    if run.push:
        ax.axvline(run.push[0], color=PUSH_COLOR, lw=1.0, label="push" if label else None)
    if run.summary["fell"]:
        ax.axvline(run.summary["fall_time"], color=FALL_COLOR, ls="--", lw=1.0,
                   label=run.fall_text() if label else None)


def draw_world_sticks(ax, run):
    col = run.col
    rows = biped_plot.rows_at_period(col["t"], FRAME_S)
    for r in rows:
        q = [col[f"q{i}"][r] for i in files.JOINTS]
        biped_plot.draw_robot(ax, q, (col["stance_foot_x"][r], 0.0), col["stance"][r] == "L",
                              alpha=0.55, lw=0.8)
    last = len(col["t"]) - 1
    if run.summary["fell"]:
        q = [col[f"q{i}"][last] for i in files.JOINTS]
        p = biped_plot.draw_robot(ax, q, (col["stance_foot_x"][last], 0.0),
                                  col["stance"][last] == "L", lw=2.5)
        ax.annotate(run.fall_text(), p["top"], xytext=(10, 10), textcoords="offset points",
                    color=FALL_COLOR, fontsize=9, weight="bold")
    if run.push:
        r = next(i for i, t in enumerate(col["t"]) if t >= run.push[0])
        hip = (col["hip_x"][r], biped_plot.joint_positions(
            [col[f"q{i}"][r] for i in files.JOINTS])["hip"][1])
        ax.annotate("push", hip, xytext=(hip[0] - 0.35, hip[1]), color=PUSH_COLOR,
                    arrowprops=dict(arrowstyle="->", color=PUSH_COLOR, lw=1.5), va="center")
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")


def gait_pitch_cycle(gait_path):
    """The left thigh's pitch over one left-stance and one left-swing step of
    the gait (eq. 33): (pitch list, rate list)."""
    _, g = files.read_gait(gait_path)
    n = len(g["t"])
    stance = [(g["q1"][j] + g["q2"][j], g["qd1"][j] + g["qd2"][j]) for j in range(n)]
    swing = [(sum(g[f"q{i}"][j] for i in range(1, 5)), sum(g[f"qd{i}"][j] for i in range(1, 5)))
             for j in range(n)]
    both = stance + swing
    return [p for p, _ in both], [r for _, r in both]


def draw_phase(ax, run, gait_path):
    pitch, rate = run.col["pitch"], run.col["pitch_rate"]
    t = run.col["t"]
    points = list(zip(pitch, rate))
    segments = [[points[k], points[k + 1]] for k in range(len(points) - 1)]
    lines = LineCollection(segments, cmap="viridis", lw=1.0)
    lines.set_array(t[:-1])
    ax.add_collection(lines)
    plt.colorbar(lines, ax=ax, label="t (s)")
    ref_pitch, ref_rate = gait_pitch_cycle(gait_path)
    ax.plot(ref_pitch, ref_rate, ls="--", color="0.5", lw=1.0, label="gait (one stride)")
    ax.plot(pitch[0], rate[0], "o", color="green", label="start")
    if run.push:
        r = next(i for i, tt in enumerate(t) if tt >= run.push[0])
        ax.plot(pitch[r], rate[r], "o", color=PUSH_COLOR, label="push")
    if run.summary["fell"]:
        ax.plot(pitch[-1], rate[-1], "x", color=FALL_COLOR, ms=10, mew=2, label=run.fall_text())
    finite = [(p, r) for p, r in points if math.isfinite(p) and math.isfinite(r)]
    ax.set_xlim(min(p for p, _ in finite) - 0.05, max(p for p, _ in finite) + 0.05)
    ax.set_ylim(min(r for _, r in finite) - 0.2, max(r for _, r in finite) + 0.2)
    ax.set_xlabel("left thigh pitch θ (rad)")
    ax.set_ylabel("pitch rate θ̇ (rad/s)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")


def figure_stick_phase(run, gait_path, title, png):
    fig, (ax_stick, ax_phase) = plt.subplots(2, 1, figsize=(15, 9),
                                             gridspec_kw={"height_ratios": [1, 1.4]})
    draw_world_sticks(ax_stick, run)
    ax_stick.set_title(f"a) stick diagram, a posture every {1000 * FRAME_S:.0f} ms "
                       "(blue: left leg, red: right leg)")
    draw_phase(ax_phase, run, gait_path)
    ax_phase.set_title("b) phase portrait of the left thigh's pitch (eq. 33)")
    fig.suptitle(f"{title} — {run.name}: {run.fall_text()}", fontsize=11)
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, png, DPI)
    plt.close(fig)


def clip_axis(ax, values, limit):
    """Limits a y axis to +-limit when the values go beyond it; says so."""
    finite = [abs(v) for v in values if math.isfinite(v)]
    extreme = max(finite) if finite else 0.0
    if extreme > limit:
        ax.set_ylim(-limit, limit)
        ax.text(0.01, 0.95, f"axis clipped at ±{limit:g}; max |value| = {extreme:.3g}",
                transform=ax.transAxes, fontsize=8, va="top")


def pulled_spans(t, f1v):
    """[start, end) time spans of the rows where f1v <= 0: the pinned foot is
    pulled down and xcop = -u1 / f1v means nothing there."""
    spans, start = [], None
    for k in range(len(t)):
        pulled = not f1v[k] > 0
        if pulled and start is None:
            start = t[k]
        if not pulled and start is not None:
            spans.append((start, t[k]))
            start = None
    if start is not None:
        spans.append((start, t[-1]))
    return spans


def hip_and_com(run):
    """What Figs. 5 and 7 could plot, hip or centre of mass, from the run's
    rows: each one's x range relative to the stance ankle, and its largest ẋ
    before the push and from the push on (with its time)."""
    col = run.col
    push = run.push[0] if run.push else math.inf
    found = {}
    for point, x, vx in (("hip", "hip_x_rel", "hip_vx"), ("com", "com_x_rel", "com_vx")):
        before = [v for t, v in zip(col["t"], col[vx]) if t < push]
        after = [(v, t) for t, v in zip(col["t"], col[vx]) if t >= push]
        peak = max(after) if after else (None, None)
        found[point] = {"x_rel_min": min(col[x]), "x_rel_max": max(col[x]),
                        "max_vx_before_push": max(before) if before else None,
                        "peak_vx_after_push": peak[0], "peak_time": peak[1]}
    return found


def figure_hip_xcop(run, title, png):
    col = run.col
    fig, axes = plt.subplots(3, 1, figsize=(10, 8), sharex=True)
    xcop = [x if f > 0 else math.nan for x, f in zip(col["xcop"], col["f1v"])]
    panels = [([("hip", col["hip_x_rel"]), ("centre of mass", col["com_x_rel"])],
               "a) x of the hip and of the centre of mass, relative to the stance ankle (m)"),
              ([("hip", col["hip_vx"]), ("centre of mass", col["com_vx"])],
               "b) ẋ of the hip and of the centre of mass (m/s)"),
              ([(None, xcop)], "c) xcop relative to the stance ankle (m), where f1v > 0")]
    for ax, (curves, label) in zip(axes, panels):
        for name, values in curves:
            ax.plot(col["t"], values, lw=1.0, label=name)
        ax.set_ylabel(label.split(") ")[1].split(",")[0].split(" of the")[0], fontsize=9)
        ax.set_title(label, fontsize=10, loc="left")
        ax.grid(alpha=0.3)
        mark_time_events(ax, run, label=ax is axes[0])
    for bound in (-XCOP_REGION_M, XCOP_REGION_M):
        axes[2].axhline(bound, color="0.3", ls=":", lw=1.0)
    for k, (start, end) in enumerate(pulled_spans(col["t"], col["f1v"])):
        axes[2].axvspan(start, end, color="0.8",
                        label="f1v ≤ 0: the pinned foot is pulled" if k == 0 else None)
    clip_axis(axes[2], xcop, XCOP_AXIS_LIMIT_M)
    for ax in axes:
        if ax.get_legend_handles_labels()[1]:
            ax.legend(fontsize=8, loc="lower right")
    axes[2].set_xlabel("t (s)")
    fig.suptitle(f"{title} — {run.name}: {run.fall_text()}; "
                 f"max |xcop| = {run.summary['max_abs_xcop']:.3g} m", fontsize=11)
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, png, DPI)
    plt.close(fig)


def figure_torques(runs, title, png):
    fig, axes = plt.subplots(5, 1, figsize=(10, 11), sharex=True)
    colors = ("tab:blue", "tab:orange")
    for run, color in zip(runs, colors):
        label = (f"{run.summary['controller']}: ∫uᵀu = {run.summary['sum_sq_torque']:.0f}, "
                 f"{run.fall_text()}")
        for i, ax in zip(files.JOINTS, axes):
            ax.plot(run.col["t"], run.col[f"u{i}"], color=color, lw=0.9,
                    label=label if i == 1 else None)
            if run.summary["fell"]:
                ax.axvline(run.summary["fall_time"], color=color, ls="--", lw=1.0)
    for i, ax in zip(files.JOINTS, axes):
        ax.set_ylabel(f"u{i} (N·m)")
        ax.grid(alpha=0.3)
        if runs[0].push:
            ax.axvline(runs[0].push[0], color=PUSH_COLOR, lw=1.0)
    axes[0].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("t (s)")
    fig.suptitle(f"{title} (red: push; dashed: a fall)", fontsize=11)
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, png, DPI)
    plt.close(fig)


def figure_poincare(runs, title, png):
    """One panel per case: each setting's Poincare error to the gait at its
    impacts (log scale), a fall marked by a cross after its last impact."""
    fig, axes = plt.subplots(2, 2, figsize=(11, 7.5), sharey=True)
    cases = {}
    for run in runs:
        cases.setdefault(run.name.split("_")[-2], []).append(run)
    controllers = [r.name.rsplit("_", 2)[0] for r in cases[POINCARE_CASES[0]]]
    colors = dict(zip(controllers, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    for ax, case in zip(axes.flat, POINCARE_CASES):
        for run in cases[case]:
            label = run.name.rsplit("_", 2)[0]
            errors = run.summary["poincare_error"] or []
            times = run.summary["impact_times"][:len(errors)]
            ax.plot(times, errors, "o-", color=colors[label], ms=3, lw=1.0,
                    label=f"{label}: {'falls' if run.summary['fell'] else 'walks'}")
            if run.summary["fell"] and errors:
                ax.plot([run.summary["fall_time"]], [errors[-1]], "x", color=colors[label],
                        ms=8, mew=2)
            elif run.summary["fell"]:  # before its first impact: at the panel's foot
                ax.plot([run.summary["fall_time"]], [0.04], "x", color=colors[label], ms=8,
                        mew=2, transform=transforms.blended_transform_factory(ax.transData,
                                                                              ax.transAxes))
        push = cases[case][0].push
        if push:
            ax.axvline(push[0], color=PUSH_COLOR, lw=1.0)
        ax.set_yscale("log")
        ax.set_title(f"{case}: {labels.disturbance_text(cases[case][0].node)}", fontsize=9)
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=7, loc="best")
    for ax in axes[:, 0]:
        ax.set_ylabel("Poincaré error to the gait")
    fig.suptitle(f"{title}\n(pinned foot; ×: a fall, at a panel's foot if before any impact; "
                 f"red: the push)", fontsize=10)
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, png, DPI)
    plt.close(fig)


def figure_animation(run, title, png):
    col = run.col
    rows = biped_plot.rows_at_period(col["t"], FRAME_S)
    frames = rows + [rows[-1]] * GIF_HOLD_FRAMES
    if run.summary["fell"]:
        frames = rows + [len(col["t"]) - 1] * GIF_HOLD_FRAMES
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.axhline(0.0, color="0.4", lw=1.0)
    ax.set_ylim(-0.05, 1.65)
    ax.set_aspect("equal")
    # One set of artists whose data each frame replaces (redrawing the axes
    # for every frame costs ~10x more).
    stance_line, = ax.plot([], [], "-", lw=2.5)
    swing_line, = ax.plot([], [], "-", lw=2.5)
    torso_line, = ax.plot([], [], "-", lw=2.5, color=biped_plot.TORSO_COLOR)
    push_arrow = ax.annotate("", (0.0, 0.75), xytext=(-0.4, 0.75),
                             arrowprops=dict(arrowstyle="->", color=PUSH_COLOR, lw=2))
    heading = ax.set_title("", fontsize=9)

    def draw(r):
        q = [col[f"q{i}"][r] for i in files.JOINTS]
        p = biped_plot.joint_positions(q, (col["stance_foot_x"][r], 0.0))
        left = col["stance"][r] == "L"
        for line, chain, color in (
                (stance_line, ("ankle", "knee", "hip"),
                 biped_plot.LEFT_LEG_COLOR if left else biped_plot.RIGHT_LEG_COLOR),
                (swing_line, ("hip", "swing_knee", "swing_foot"),
                 biped_plot.RIGHT_LEG_COLOR if left else biped_plot.LEFT_LEG_COLOR),
                (torso_line, ("hip", "top"), biped_plot.TORSO_COLOR)):
            line.set_data([p[k][0] for k in chain], [p[k][1] for k in chain])
            line.set_color(color)
        hip_x = col["hip_x"][r]
        ax.set_xlim(hip_x - GIF_VIEW_HALF_WIDTH_M, hip_x + GIF_VIEW_HALF_WIDTH_M)
        status = f"t = {col['t'][r]:.2f} s"
        pushed = bool(run.push) and run.push[0] <= col["t"][r] < run.push[1] + FRAME_S
        if pushed:
            status += "  PUSH"
        push_arrow.xy = (hip_x, 0.75)
        push_arrow.set_position((hip_x - 0.4, 0.75))
        push_arrow.set_visible(pushed)
        if run.summary["fell"] and r == len(col["t"]) - 1:
            status += f"  {run.fall_text()}"
        heading.set_text(f"{title}\n{status}")

    movie = animation.FuncAnimation(fig, draw, frames=frames)
    root, extension = os.path.splitext(png)
    tmp = f"{root}.tmp.{os.getpid()}{extension}"
    try:
        movie.save(tmp, writer=animation.PillowWriter(fps=round(1.0 / FRAME_S)), dpi=GIF_DPI)
        os.replace(tmp, png)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    plt.close(fig)


def draw_one(spec, results, results_path, runs_dir, out_dir):
    """Draws one figure; returns its manifest entry."""
    file_name, kind, names, paper_figure, title = spec
    png = os.path.join(out_dir, file_name)
    if kind == "gait":
        gait = results["gaits"][names[0]]
        plot_gait.draw_gait(gait["file"], png, FRAME_S, title=f"{title}: {gait['file']}")
        height, node, _ = protocol.lowest_swing_foot(
            gait["header"], f"{results_path}: gaits.{names[0]}.header")
        caption = (f"{title} ({gait['file']}, T = {float(gait['header']['T']):.4f} s, step "
                   f"{float(gait['header']['step_length']):.4f} m): a) one step every "
                   f"{1000 * FRAME_S:.0f} ms, b) torques. Lowest swing foot over nodes 1…N−1: "
                   f"{labels.length_text(height)} at node {node}.")
        return {"file": file_name, "paper_figure": paper_figure, "caption": caption}
    runs = [Run(n, results["runs"][n], runs_dir, results_path) for n in names]
    if kind == "poincare":
        figure_poincare(runs, title, png)
        caption = (f"{title}: the post-impact state's distance to the gait's (the report's "
                   f"Poincaré error) at each impact, pinned foot; " +
                   "; ".join(f"`{r.name}`: {r.fall_text()}" for r in runs
                             if r.name.endswith("_E0_pinned")) + " in E0.")
        return {"file": file_name, "paper_figure": paper_figure, "caption": caption,
                "runs": names}
    title = run_title(title, runs)
    extra = {}
    if kind == "stick_phase":
        closed_loop_gait = results["gaits"][results["closed_loop_gait"]]["file"]
        figure_stick_phase(runs[0], closed_loop_gait, title, png)
    elif kind == "hip_xcop":
        figure_hip_xcop(runs[0], title, png)
        extra = {"hip_and_com": hip_and_com(runs[0])}
    elif kind == "torques":
        figure_torques(runs, title, png)
    elif kind == "animation":
        figure_animation(runs[0], title, png)
    else:
        raise ValueError(f"unknown figure kind {kind}")
    caption = f"{title}. " + "; ".join(
        f"`{r.name}` ({r.flags_text()}): {r.fall_text()}" for r in runs) + "."
    return dict({"file": file_name, "paper_figure": paper_figure, "caption": caption,
                 "runs": names}, **extra)


def draw_robustness(path, out_dir):
    """The robustness analysis' push map (biped_experiments/robustness.py);
    returns its manifest entry."""
    doc = files.read_json(path)
    for key in ("results", "push_range", "grid", "paper_marks_ns"):
        if key not in doc:
            raise files.InputError(f"{path}: missing '{key}'")
    file_name = "robustness_push_map.png"
    robustness.draw_push_map(doc, os.path.join(out_dir, file_name))
    grid = doc["grid"]
    caption = (f"Push map: the largest impulse survived (pinned foot, {grid['duration_s']:g} s "
               f"runs) vs the phase of the step from E0's second impact at which the 0.01 s "
               f"push starts, forward (solid) and backward (dashed), per controller setting "
               f"({', '.join(f'`{k}`' for k in doc['results'])}; a setting that falls "
               f"undisturbed has no line); {grid['phases']} phases, scan step "
               f"{doc['push_range']['step']:g} N·s, bisection to "
               f"{doc['push_range']['tolerance']:g} N·s; open circles: survived the scan's top "
               f"({doc['push_range']['hi']:g} N·s). Dotted: the paper's 40 N·s (§4.1) and "
               f"17 N·s (§4.4).")
    return {"file": file_name, "paper_figure": "Robustness", "caption": caption,
            "robustness": path}


GAIT_LIBRARY_FIGURE = "gait_library.png"


def draw_gait_library(folder, out_dir):
    """The gait library (tools/experiments/gait_library.py) against vd: T and
    the step length, each joint's peak |u|, and both costs of transport;
    returns its manifest entry."""
    rows = library.read_index(folder)
    vd = [r["vd_mps"] for r in rows]
    peaks = {i: [] for i in range(2, 6)}  # u1 = 0 in the gait problem
    for r in rows:
        _, columns = files.read_gait(r["path"])
        for i in peaks:
            peaks[i].append(max(abs(x) for x in columns[f"u{i}"]))
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    ax.plot(vd, [r["T_s"] for r in rows], "o-", color="C0", label="T (s)")
    ax.set_xlabel("vd (m/s)")
    ax.set_ylabel("T (s)", color="C0")
    twin = ax.twinx()
    twin.plot(vd, [r["step_length_m"] for r in rows], "s--", color="C1")
    twin.set_ylabel("step length (m)", color="C1")
    ax.set_title("step duration and length")
    ax = axes[1]
    names = {2: "stance knee", 3: "stance hip", 4: "swing hip", 5: "swing knee"}
    for i, values in peaks.items():
        ax.plot(vd, values, "o-", label=f"u{i} ({names[i]})", markersize=3)
    ax.set_xlabel("vd (m/s)")
    ax.set_ylabel("peak |u| over the step (N·m)")
    ax.legend(fontsize=8)
    ax.set_title("peak torques")
    ax = axes[2]
    ax.plot(vd, [r["cot_torque_per_m"] for r in rows], "o-", color="C2")
    ax.set_xlabel("vd (m/s)")
    ax.set_ylabel("∫uᵀu dt per metre (N²m s)", color="C2")
    twin = ax.twinx()
    twin.plot(vd, [r["cot_mech"] for r in rows], "s--", color="C3")
    twin.set_ylabel("mechanical CoT ∫Σ|u·q̇| dt / (m g d)", color="C3")
    ax.set_title("cost of transport")
    for ax in axes:
        ax.grid(alpha=0.3)
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, os.path.join(out_dir, GAIT_LIBRARY_FIGURE), DPI)
    plt.close(fig)
    caption = (f"The gait library ({len(rows)} gaits, vd = {vd[0]:.2f}…{vd[-1]:.2f} m/s, "
               f"`{folder}`): left, T (circles) and the step length (squares, the same at "
               "every speed: Table 2's qf fixes it); middle, each joint's largest |u| over "
               "the nodes; right, ∫uᵀu dt over a step per metre walked (circles) and the "
               "mechanical cost of transport ∫Σ|uᵢq̇ᵢ| dt / (m g d) (squares; q̇ the relative "
               "joint rates, trapezoid rule over the nodes).")
    return {"file": GAIT_LIBRARY_FIGURE, "paper_figure": "Gait library", "caption": caption,
            "gait_library": folder}


SPEED_COMMAND_FIGURE = "speed_command.png"


def draw_speed_command(path, out_dir):
    """The speed command experiment (tools/experiments/speed_command.py):
    each step's mean speed against its end time and the command, for every
    setting on the pinned foot with the default (impact) switch, without a
    push and with the push at the first change; returns its manifest entry."""
    doc = files.read_json(path)
    for key in ("runs", "speed_command", "tolerance"):
        if key not in doc:
            raise files.InputError(f"{path}: missing '{key}'")
    try:
        command = [(float(t), float(v)) for t, v in doc["speed_command"]]
        duration = float(doc["duration_s"])
        runs = [r for r in doc["runs"].values()
                if r["contact"] == "pinned" and r["switch"] == "impact"]
        for r in runs:
            for piece in r["pieces"]:
                if len(piece["step_end_times_s"]) != len(piece["step_speeds_mps"]):
                    raise ValueError("step_end_times_s and step_speeds_mps differ in length")
    except (KeyError, TypeError, ValueError, AttributeError) as e:
        raise files.InputError(f"{path}: not a speed command experiment ({e})")
    first_change = command[1][0] if len(command) > 1 else None
    panels = [("no push", [r for r in runs if r["push_time_s"] is None]),
              (f"40 N·s push at {first_change:g} s" if first_change is not None else "push",
               [r for r in runs if r["push_time_s"] is not None and
                first_change is not None and abs(r["push_time_s"] - first_change) < 1e-9])]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.2), sharey=True)
    for ax, (title, chosen) in zip(axes, panels):
        ts = [t for t, _ in command] + [duration]
        for (t0, v), t1 in zip(command, ts[1:]):
            ax.plot([t0, t1], [v, v], color="black", linewidth=1.2)
            ax.fill_between([t0, t1], v * (1 - doc["tolerance"]), v * (1 + doc["tolerance"]),
                            color="0.85", linewidth=0)
        for i, run in enumerate(chosen):
            times, speeds = [], []
            for piece in run["pieces"]:
                times += piece["step_end_times_s"]
                speeds += piece["step_speeds_mps"]
            label = run["controller"] + (f" (falls at {run['fall_time_s']:.2f} s)"
                                         if run["fell"] else "")
            ax.plot(times, speeds, "o-", markersize=3, color=f"C{i}", label=label)
        ax.set_xlim(0, duration)
        ax.set_xlabel("time (s)")
        ax.set_title(f"pinned foot, switch at the impact, {title}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    axes[0].set_ylabel("step's mean speed (m/s)")
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, os.path.join(out_dir, SPEED_COMMAND_FIGURE), DPI)
    plt.close(fig)
    text = ", then ".join(f"{v:g} m/s from {t:g} s" for t, v in command)
    caption = (f"The speed command ({text}; black, with the "
               f"±{100 * doc['tolerance']:g} % band in grey): each step's mean speed (hip x "
               "from impact to impact over the step's time) at the step's end, per setting, "
               "pinned foot, the reference switched at the impact; left undisturbed, right "
               "with the 40 N·s push at the first change.")
    return {"file": SPEED_COMMAND_FIGURE, "paper_figure": "Speed command", "caption": caption,
            "speed_command": path}


def check_results(path, results):
    """The entries the figures need, or an InputError naming the first gap."""
    for key in ("gaits", "runs"):
        if not isinstance(results.get(key), dict):
            raise files.InputError(f"{path}: missing object '{key}'")
    if results.get("closed_loop_gait") not in results["gaits"]:
        raise files.InputError(f"{path}: closed_loop_gait: missing or not a gait")
    for _, kind, names, _, _ in FIGURE_SPECS:
        table = results["gaits"] if kind == "gait" else results["runs"]
        for name in names:
            if name not in table:
                raise files.InputError(
                    f"{path}: missing {'gait' if kind == 'gait' else 'run'} '{name}'")


def main():
    parser = cli.FlagParser(description=__doc__.splitlines()[0])
    parser.add_argument("--results", default="report/results.json")
    parser.add_argument("--runs_dir", default="build/reproduction/runs")
    parser.add_argument("--out_dir", default="report/figures")
    parser.add_argument("--jobs", type=int, default=os.cpu_count())
    parser.add_argument("--robustness", default="",
                        help="the robustness analysis' JSON: its push map too (empty: none)")
    parser.add_argument("--gait_library", default="",
                        help="a gait library's folder (index.csv): its figure too (empty: "
                             "none)")
    parser.add_argument("--speed_command", default="",
                        help="the speed command experiment's JSON: its figure too (empty: "
                             "none)")
    a = parser.parse_args()
    cli.at_least_one("jobs", a.jobs)
    started = time.monotonic()
    try:
        results = files.read_json(a.results)
        check_results(a.results, results)
        os.makedirs(a.out_dir, exist_ok=True)
        with concurrent.futures.ProcessPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            futures = [pool.submit(draw_one, spec, results, a.results, a.runs_dir, a.out_dir)
                       for spec in FIGURE_SPECS]
            entries = []
            robustness_future = (pool.submit(draw_robustness, a.robustness, a.out_dir)
                                 if a.robustness else None)
            library_future = (pool.submit(draw_gait_library, a.gait_library, a.out_dir)
                              if a.gait_library else None)
            for spec, future in zip(FIGURE_SPECS, futures):
                entries.append(future.result())
                print(f"plot_report: wrote {os.path.join(a.out_dir, spec[0])}", file=sys.stderr)
            speed_future = (pool.submit(draw_speed_command, a.speed_command, a.out_dir)
                            if a.speed_command else None)
            for future in (robustness_future, library_future, speed_future):
                if future:
                    entries.append(future.result())
                    print(f"plot_report: wrote {os.path.join(a.out_dir, entries[-1]['file'])}",
                          file=sys.stderr)
    except files.InputError as e:
        files.fail(e)
    manifest = {"generated_by": "tools/plotting/plot_report.py", "results": a.results,
                "elapsed_s": time.monotonic() - started, "figures": entries}
    path = os.path.join(a.out_dir, "figures.json")
    files.write_text_atomically(path, json.dumps(manifest, indent=1) + "\n")
    print(f"plot_report: wrote {path} ({manifest['elapsed_s']:.1f} s)", file=sys.stderr)


if __name__ == "__main__":
    main()
