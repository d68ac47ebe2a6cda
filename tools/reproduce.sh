#!/usr/bin/env bash
# The main job of the README: installs what is missing, builds in Release, and
# evaluates the model at the paper's pre-impact posture qf.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
"$root/tools/install_deps.sh"
BUILD_DIR="$root/build" "$root/tools/build.sh"

echo "== The model at the paper's pre-impact posture qf (Table 2, projected)" >&2
"$root/build/tools/inspect_model" --q=qf --qd=0,0,0,0,0
