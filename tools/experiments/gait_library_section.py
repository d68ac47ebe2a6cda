"""The report's gait library section (tools/experiments/make_report.py): the
library the main job regenerated (tools/experiments/gait_library.py, recorded
in results.json's "gait_library"), whether it is byte for byte the committed
data/gait_library, its wall time, a table of vd, T, J1 and the costs of
transport from its index, and the figure.  Every number comes from the index
and results.json."""
from biped_experiments import library
from biped_experiments.markdown import table

# The figure's file in the manifest (plot_report.py draws it).
FIGURE_FILE = "gait_library.png"


def gait_library_section(node, manifest):
    """The section's Markdown, or None when the run has no library; node is
    results.json (a results.Node)."""
    if not node.has("gait_library"):
        return None
    entry = node["gait_library"]
    folder = entry["dir"].string()
    rows = library.read_index(folder)
    committed = entry["committed"]
    differing = [d.string() for d in committed["differing_files"].items()]
    same = ("byte for byte the committed `" + committed["dir"].string() + "`" if not differing
            else "**not** the committed `" + committed["dir"].string() + "`: " +
            ", ".join(f"`{d}`" for d in differing) + " differ")
    speed_error = max(abs(r["step_length_m"] / r["T_s"] / r["vd_mps"] - 1) for r in rows)
    lines = [
        "## The gait library over walking speeds", "",
        f"`tools/experiments/gait_library.py` (run by the main job into `{folder}`): the "
        f"experiments' problem (`{entry['flagfile'].string()}`, only `--vd` changed) at "
        f"{len(rows)} speeds, vd = {rows[0]['vd_mps']:.2f}…{rows[-1]['vd_mps']:.2f} m/s, "
        f"vd = {entry['start_vd'].num():.2f} from the plain interpolation, then two chains "
        "outward in parallel, each gait warm-started from its neighbour's "
        "(`optimize_gait --init_gait`, T scaled by the ratio of the speeds). Every gait met "
        "optimize_gait's tolerances and the contact checks (f1v > 0 at every node, the impact "
        "impulse upward, the old stance foot lifting off) and the swing foot stays above the "
        "ground on the interpolant. Wall time of the whole library: "
        f"**{entry['wall_time_s'].num():.2f} s** on this run; it is {same}.", "",
        "Table 2's qf fixes the pre-impact posture, so every gait has the same step length "
        f"({rows[0]['step_length_m']:.4f} m) and T is set by the speed (the mean speed "
        f"step / T is within {100 * speed_error:.1f} % of vd: the wv term is a penalty): a "
        "property of the paper's problem, kept.", "",
        table(["vd (m/s)", "T (s)", "J1", "∫uᵀu dt per step (N²m²s)", "per metre",
               "mechanical CoT"],
              [[f"{r['vd_mps']:.2f}", f"{r['T_s']:.4f}", f"{r['J1']:.5f}",
                f"{r['sum_sq_torque_per_step']:.1f}", f"{r['cot_torque_per_m']:.1f}",
                f"{r['cot_mech']:.4f}"] for r in rows]), "",
    ]
    if any(e["file"].string() == FIGURE_FILE for e in manifest["figures"].items()):
        lines += [f"Figure: `figures/{FIGURE_FILE}` (T, step length, peak torques and both "
                  "costs of transport against vd).", ""]
    return "\n".join(lines)
