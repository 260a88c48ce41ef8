#!/usr/bin/env bash
# quadgait's one entry point for people and CI: installs what is missing, builds, then runs.
#   ./dev.sh trial [SCENARIO] [ARGS...]   default trot trial (scenarios/trot_phi0.toml, outputs in out/)
#   ./dev.sh test                         the whole test suite (release build), fmt and clippy
#   ./dev.sh setup                        only install the system packages and build
set -euo pipefail
cd "$(dirname "$0")"

APT_PACKAGES=(pkg-config g++ libdart-dev libdart-utils-urdf-dev libdart-collision-ode-dev
  libdart-collision-bullet-dev libfontconfig1-dev libfreetype-dev fonts-dejavu-core)
TEST_PACKAGES=(chromium parallel)

install_missing() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  echo "dev.sh: installing ${missing[*]}" >&2
  local sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -q </dev/null
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" </dev/null
}

need_cargo() {
  if ! command -v cargo >/dev/null 2>&1; then
    [ -x "$HOME/.cargo/bin/cargo" ] && export PATH="$HOME/.cargo/bin:$PATH"
  fi
  command -v cargo >/dev/null 2>&1 || {
    echo "dev.sh: cargo not found: install a Rust toolchain >= 1.85 (https://rustup.rs) and run again" >&2
    exit 2
  }
}

cmd="${1:-trial}"
[ $# -gt 0 ] && shift
case "$cmd" in
  setup)
    install_missing "${APT_PACKAGES[@]}"; need_cargo
    cargo build --release --workspace ;;
  trial | plan)
    install_missing "${APT_PACKAGES[@]}"; need_cargo
    cargo build --release -q
    scenario="${1:-scenarios/trot_phi0.toml}"
    [ $# -gt 0 ] && shift
    name="$(basename "$scenario" .toml)"
    [ "$cmd" = plan ] && name="plan_$name"
    exec ./target/release/quadgait "$cmd" "$scenario" --out "out/$name" "$@" ;;
  test)
    install_missing "${APT_PACKAGES[@]}" "${TEST_PACKAGES[@]}"; need_cargo
    cargo test --release --workspace --no-fail-fast
    # Only quadgait-dart (and the application) may know C++: the other crates build without libdart.
    for c in quadgait-scenario quadgait-footplan quadgait-ismpc quadgait-planner quadgait-robot quadgait-control quadgait-qp quadgait-terrain quadgait-viz; do
      if cargo tree -q -p "$c" -e normal,build --prefix none | grep -qE '^(quadgait-dart|cxx|cxx-build) '; then
        echo "dev.sh: $c depends on quadgait-dart or cxx" >&2
        exit 1
      fi
    done
    cargo fmt --all -- --check
    cargo clippy --workspace --all-targets -- -D warnings ;;
  *)
    echo "usage: ./dev.sh trial [SCENARIO] [ARGS...] | plan [SCENARIO] [ARGS...] | test | setup" >&2
    exit 2 ;;
esac
