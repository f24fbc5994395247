# Shared by the project's two top-level commands: installs what is missing from Debian packages,
# configures and builds, and times each stage. Source it; do not run it.
set -euo pipefail

FF_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
FF_BUILD=${FF_BUILD:-$FF_ROOT/build/host}
FF_PACKAGES=(cmake ninja-build g++ libeigen3-dev libgtest-dev libgmock-dev liburdfdom-dev
             libyaml-cpp-dev libcli11-dev nlohmann-json3-dev python3-matplotlib python3-numpy python3-can python3-yaml
             clang-tidy-14 cppcheck gcovr slurmctld slurmd slurm-client munge)

ff_stage_name=""
ff_stage_start=0
ff_stage() {  # ff_stage NAME: ends the previous stage (printing its time) and starts NAME
  local now
  now=$(date +%s%N)
  if [ -n "$ff_stage_name" ]; then
    local ms=$(( (now - ff_stage_start) / 1000000 ))
    printf '[stage] %-10s %4d.%01d s\n' "$ff_stage_name" $((ms / 1000)) $(( (ms % 1000) / 100 ))
  fi
  ff_stage_name=${1:-}
  ff_stage_start=$now
  [ -z "$ff_stage_name" ] || echo "[stage] $ff_stage_name ..."
}

ff_install_missing() {
  local missing=()
  for p in "${FF_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  if [ ${#missing[@]} -gt 0 ]; then
    echo "installing: ${missing[*]}"
    local sudo=""
    [ "$(id -u)" = 0 ] || sudo=sudo
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
  fi
}

ff_build() {  # ff_build [cmake arguments...]: configures (Release) and builds $FF_BUILD
  cmake -S "$FF_ROOT" -B "$FF_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >/dev/null
  cmake --build "$FF_BUILD" -j "$(nproc)"
}
