#!/usr/bin/python3
"""Draws a gait file like the paper's Fig. 3: (a) the stick diagram of one
step every 50 ms, (b) the torques versus time.

  /usr/bin/python3 tools/plotting/plot_gait.py data/gait_vd0.5.csv fig3.png [--frame_s=0.05]

A bad flag or a bad gait file: one line naming it, exit 2.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import biped_plot  # noqa: E402  (puts tools/experiments on sys.path)
from biped_experiments import cli, files  # noqa: E402

import matplotlib  # noqa: E402
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

FRAME_S = 0.05  # the paper's stick diagrams: one posture every 50 ms
DPI = 110


def draw_gait(gait_path, png_path, frame_s=FRAME_S, title=None):
    """Writes the figure of one gait file; raises files.InputError."""
    header, col = files.read_gait(gait_path)
    t = col["t"]
    fig, (ax_stick, ax_u) = plt.subplots(1, 2, figsize=(12, 4.5),
                                         gridspec_kw={"width_ratios": [1.2, 1]})
    frames = int(t[-1] / frame_s + 1e-9) + 1
    for k in range(frames):
        tk = k * frame_s
        q = [biped_plot.interpolate(t, col[f"q{i}"], tk) for i in files.JOINTS]
        shade = 0.25 + 0.75 * k / max(1, frames - 1)
        biped_plot.draw_stick(ax_stick, q, color=(0.1, 0.2, 0.6), alpha=shade, lw=1.2)
    biped_plot.draw_stick(ax_stick, [col[f"q{i}"][-1] for i in files.JOINTS], color="r",
                          lw=1.5)
    ax_stick.axhline(0.0, color="0.4", lw=0.8)
    ax_stick.set_aspect("equal")
    ax_stick.set_xlabel("x (m)")
    ax_stick.set_ylabel("y (m)")
    ax_stick.set_title(f"a) one step every {1000 * frame_s:.0f} ms "
                       f"(T = {float(header.get('T', t[-1])):.3f} s; red: pre-impact)")
    for i in files.JOINTS:
        ax_u.plot(t, col[f"u{i}"], label=f"u{i}")
    ax_u.set_xlabel("t (s)")
    ax_u.set_ylabel("torque (N·m)")
    ax_u.set_title("b) torques")
    ax_u.grid(alpha=0.3)
    ax_u.legend(ncol=5, fontsize=8)
    if title:
        fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    biped_plot.save_figure_atomically(fig, png_path, DPI)
    plt.close(fig)


def main():
    parser = cli.FlagParser(description=__doc__.splitlines()[0])
    parser.add_argument("gait", help="gait file (docs/conventions.md)")
    parser.add_argument("png", help="figure to write")
    parser.add_argument("--frame_s", type=float, default=FRAME_S,
                        help="stick diagram period (s)")
    args = parser.parse_args()
    if not args.frame_s > 0:
        cli.flag_error("frame_s", "must be > 0")
    try:
        draw_gait(args.gait, args.png, args.frame_s)
    except files.InputError as e:
        files.fail(e)


if __name__ == "__main__":
    main()
