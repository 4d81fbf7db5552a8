# Shared by scripts/test and scripts/demo: install what is missing, then configure and build.
# Usage: lm_build BUILD_DIR [extra cmake args...]
lm_root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"

lm_setup() {
  if [ "$(id -u)" -eq 0 ]; then
    "$lm_root/scripts/setup"
  else
    # Not root: setup can only check; it exits non-zero naming what is missing.
    "$lm_root/scripts/setup" || { echo "run 'sudo scripts/setup' first" >&2; exit 1; }
  fi
}

lm_build() {
  local dir="$1"; shift
  cmake -S "$lm_root" -B "$dir" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@" >"$dir.configure.log" 2>&1 || {
    cat "$dir.configure.log" >&2; echo "configure failed (log: $dir.configure.log)" >&2; exit 1; }
  cmake --build "$dir" -j "$(nproc)"
}
