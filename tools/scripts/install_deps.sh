#!/usr/bin/env bash
# Installs the Debian 12 packages the project needs, only those missing.
# Called by reproduce.sh and run_tests.sh; safe to run again.
set -euo pipefail

packages=(
  cmake make g++                    # toolchain
  libceres-dev libeigen3-dev        # solver and linear algebra
  libgoogle-glog-dev libgflags-dev  # logging and flags
  libgtest-dev libbenchmark-dev     # tests and benchmarks
  nlohmann-json3-dev                # tests: read the tools' JSON
  clang libfuzzer-14-dev            # tests: the fuzz targets (libFuzzer)
  coinor-libipopt-dev               # IPOPT: bench_ipopt and its test (skipped without it)
  python3-matplotlib python3-numpy  # figures (run by /usr/bin/python3) ...
  python3-pil                       # ... and the animated GIF (PillowWriter)
  python3-distributed               # Dask: every batch of simulations (runner.DaskMap)
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "install_deps: installing ${missing[*]}" >&2
sudo_cmd=()
if [ "$(id -u)" -ne 0 ]; then sudo_cmd=(sudo); fi
export DEBIAN_FRONTEND=noninteractive
"${sudo_cmd[@]}" apt-get update -qq
"${sudo_cmd[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}" >&2
