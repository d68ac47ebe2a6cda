#!/usr/bin/env bash
# The main job of the README, on a fresh Debian 12 machine: installs what is
# missing, builds in Release, then reproduces the paper's §4 end to end:
# optimizes the gaits, runs every experiment (tools/experiments/experiments.py;
# the protocol is tools/experiments/biped_experiments/protocol.py), measures
# every reading of §4.4's PD (tools/experiments/pd_study.py), draws every
# figure (tools/plotting/plot_report.py) and writes report/REPORT.md
# (tools/experiments/make_report.py).  Prints the wall time of the job after
# the build.
#
#   tools/scripts/reproduce.sh            # JOBS=n to change the parallel simulations (default: nproc)
#   ROBUSTNESS_FLAGS="--robustness_phases=20 --robustness_resolution_ns=0.5" tools/scripts/reproduce.sh
#                                         # a finer robustness grid (past the 60 s budget)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
cd "$root"
python=/usr/bin/python3  # Debian's, with python3-matplotlib (see install_deps.sh)
jobs="${JOBS:-$(nproc)}"
runs_dir=build/reproduction

"$root/tools/scripts/install_deps.sh"
echo "== Release build" >&2
BUILD_DIR="$root/build" "$root/tools/scripts/build.sh"

started_at="$(date +%s.%N)"
elapsed() { awk -v a="$started_at" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

echo "== Gaits and experiments ($jobs parallel simulations)" >&2
"$python" tools/experiments/experiments.py --jobs="$jobs" reproduce --build_dir=build \
  --data_dir=data --out_dir="$runs_dir" --report_dir=report \
  --robustness_out=report/robustness.json ${ROBUSTNESS_FLAGS:-}
echo "== The PD study ($(elapsed) s so far)" >&2
"$python" tools/experiments/pd_study.py --jobs="$jobs" --build_dir=build \
  --results=report/results.json --out=report/pd_study.json
echo "== The speed command ($(elapsed) s so far)" >&2
"$python" tools/experiments/speed_command.py --jobs="$jobs" --build_dir=build \
  --gait_library=data/gait_library --runs_dir="$runs_dir/speed_command" \
  --out=report/speed_command.json
echo "== Figures ($(elapsed) s so far)" >&2
"$python" tools/plotting/plot_report.py --jobs="$jobs" --results=report/results.json \
  --runs_dir="$runs_dir/runs" --out_dir=report/figures --robustness=report/robustness.json \
  --gait_library=report/gait_library --speed_command=report/speed_command.json
echo "== Report ($(elapsed) s so far)" >&2
"$python" tools/experiments/make_report.py --results=report/results.json \
  --pd_study=report/pd_study.json --figures=report/figures/figures.json \
  --robustness=report/robustness.json --out=report/REPORT.md --job_started_at="$started_at" \
  --speed_command=report/speed_command.json
echo "== Done: report/REPORT.md; the job after the build took $(elapsed) s" >&2
