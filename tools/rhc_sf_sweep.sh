#!/usr/bin/env bash
# The RHC's E0-E3 (pinned foot, 6 s, the landing-clearance gait) over a grid
# of endpoint weights Sf = scale * diag(1,1,1,1,1, w,w,w,w,w) (the ankle's pair
# times its torque authority, as in the working setting): does any weighting
# pass all four?  One line per (scale, w): "ok<last poincare_error>" for a run
# that walks the 6 s, "F<fall time>" for a fall.
#
#   tools/rhc_sf_sweep.sh                         # the grid of README's table
#   SCALES="1e4 3e4" QD_WEIGHTS="1e-3" tools/rhc_sf_sweep.sh
#
# Needs build/tools/simulate (tools/build.sh).  Outputs go to a temporary
# directory that is removed at the end.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
simulate="$root/build/tools/simulate"
gait="$root/data/gait_vd0.5_landing5mm.csv"
[[ -x "$simulate" ]] || { echo "rhc_sf_sweep: $simulate missing: run tools/build.sh" >&2; exit 2; }
scales=(${SCALES:-3e3 1e4 3e4 1e5})
qd_weights=(${QD_WEIGHTS:-1e-3 1e-2 3e-2 1e-1})
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

experiments=("E0:" "E1:--impulse_ns=40" "E2:--impulse_ns=40 --torso_mass_scale=1.5"
             "E3:--start=rest")
printf '%-8s %-6s' scale qd_w
for e in "${experiments[@]}"; do printf ' %-8s' "${e%%:*}"; done
printf '\n'
for s in "${scales[@]}"; do
  for w in "${qd_weights[@]}"; do
    printf '%-8s %-6s' "$s" "$w"
    for e in "${experiments[@]}"; do
      json="$work/${s}_${w}_${e%%:*}.json"
      # shellcheck disable=SC2086  # the experiment's flags split on purpose
      "$simulate" --gait="$gait" --controller=rhc --contact=pinned --duration_s=6 ${e#*:} \
        --rhc_endpoint_scale="$s" --rhc_endpoint_weights="1,1,1,1,1,$w,$w,$w,$w,$w" \
        --summary_json="$json" >/dev/null
      /usr/bin/python3 - "$json" <<'EOF'
import json, sys
d = json.load(open(sys.argv[1]))
pe = d.get("poincare_error") or [float("nan")]
cell = "F%.2f" % d["duration"] if d["fell"] else "ok%.2f" % pe[-1]
print(" %-8s" % cell, end="")
EOF
    done
    printf '\n'
  done
done
