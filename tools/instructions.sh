#!/usr/bin/env bash
# The instruction-count gate (issue 31; docs/benchmarks.md#the-gate): the solver's instructions
# in three closed loops with its default settings, counted by callgrind, against the committed
# baseline tests/records/instructions.txt.
#
#   tools/instructions.sh            compare with the baseline: exit 1 when an instructions per
#                                    Newton step or per cycle figure rose more than 3% above it
#                                    (a fall of more than 3% is reported and passes)
#   tools/instructions.sh --update   write the baseline from this run
#
# Builds tests/examples/callgrind_loops.rs in release (into cargo's target directory, which
# honours CARGO_TARGET_DIR) and runs each loop under valgrind --tool=callgrind; the callgrind
# files stay in <target>/instructions/ for callgrind_annotate. Needs valgrind. Any directory.
set -euo pipefail

usage() {
  sed -n '2,13p' "$0" | sed 's/^# \{0,1\}//'
}

update=0
case "${1:-}" in
  "") ;;
  --update) update=1 ;;
  -h | --help) usage; exit 0 ;;
  *) usage >&2; exit 2 ;;
esac
if [ $# -gt 1 ]; then usage >&2; exit 2; fi

# cargo resolves a relative CARGO_TARGET_DIR against the directory it is started in: ask it where
# the target directory is before moving to the workspace.
root="$(cd "$(dirname "$0")/.." && pwd)"
target="$(cargo metadata --manifest-path "$root/Cargo.toml" --format-version 1 --no-deps \
  | sed -n 's/.*"target_directory":"\([^"]*\)".*/\1/p')"
if [ -z "$target" ]; then
  echo "instructions.sh: cargo metadata gave no target directory" >&2
  exit 2
fi
export CARGO_TARGET_DIR="$target"
cd "$root"

if ! command -v valgrind >/dev/null; then
  echo "instructions.sh: valgrind is not installed (Debian: apt-get install valgrind)" >&2
  exit 2
fi

baseline=tests/records/instructions.txt
bin="$target/release/examples/callgrind_loops"
out="$target/instructions"
mkdir -p "$out"

# --workspace: the features of the whole workspace, as `cargo test --workspace --release` (.ci/run's
# test command, which builds the examples too) resolves them, so that nothing is built twice.
echo "== cargo build --release --workspace --example callgrind_loops" >&2
cargo build --release --workspace --example callgrind_loops >&2

# What callgrind counts in each loop (tests/examples/callgrind_loops.rs says why): the demo's loops
# wrap the measured solver's `solve` in `measured`; the reach loop owns its solver, whose `solve`
# is counted by name.
toggle() {
  case "$1" in
    fetch_seed | fetch_safe) echo '*measured*' ;;
    tiago_wb) echo '*Solver<*>::solve' ;;
  esac
}

now="$out/now.txt"
: >"$now"
for loop in fetch_seed fetch_safe tiago_wb; do
  start=$SECONDS
  printed="$(valgrind --tool=callgrind --collect-atstart=no --toggle-collect="$(toggle "$loop")" \
    --callgrind-out-file="$out/callgrind.$loop.out" --log-file="$out/valgrind.$loop.log" "$bin" "$loop")"
  # "fetch_seed: 150 cycles, 668 Newton steps"
  cycles="$(sed -n 's/^.*: \([0-9]*\) cycles, .*$/\1/p' <<<"$printed")"
  newton="$(sed -n 's/^.*cycles, \([0-9]*\) Newton steps$/\1/p' <<<"$printed")"
  instructions="$(sed -n 's/^==[0-9]*== Collected : \([0-9]*\)$/\1/p' "$out/valgrind.$loop.log")"
  if [ -z "$cycles" ] || [ -z "$newton" ] || [ -z "$instructions" ]; then
    echo "instructions.sh: $loop: no counts in its output ($printed) or in $out/valgrind.$loop.log" >&2
    exit 2
  fi
  if [ "$instructions" -eq 0 ] || [ "$newton" -eq 0 ] || [ "$cycles" -eq 0 ]; then
    echo "instructions.sh: $loop: callgrind counted $instructions instructions over $cycles cycles and $newton Newton steps" >&2
    echo "  (0 instructions: nothing matched --toggle-collect='$(toggle "$loop")'; was Solver::solve inlined into the loop?)" >&2
    exit 2
  fi
  echo "$loop: $cycles cycles, $newton Newton steps, $instructions instructions ($((SECONDS - start)) s under callgrind)" >&2
  awk -v l="$loop" -v c="$cycles" -v n="$newton" -v i="$instructions" 'BEGIN {
    printf "%s cycles %d\n%s newton_steps %d\n%s instructions %d\n", l, c, l, n, l, i
    printf "%s instructions_per_newton_step %.0f\n%s instructions_per_cycle %.0f\n", l, i / n, l, i / c
  }' >>"$now"
done

# The toolchain of the run: instruction counts depend on rustc, valgrind, glibc and the CPU that
# picks glibc's memcpy and memset (docs/benchmarks.md).
toolchain() {
  echo "# rustc: $(rustc --version)"
  echo "# valgrind: $(valgrind --version)"
  echo "# glibc: $(getconf GNU_LIBC_VERSION 2>/dev/null || echo unknown)"
  echo "# cpu: $(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo 2>/dev/null | head -n 1)"
}

if [ "$update" = 1 ]; then
  {
    echo "# The instruction-count gate's baseline: the solver's instructions (Solver::solve, counted by"
    echo "# callgrind) in three closed loops with its default settings, written by"
    echo "# \`tools/instructions.sh --update\` (tests/examples/callgrind_loops.rs, docs/benchmarks.md)."
    echo "# \`tools/instructions.sh\` (in .ci/run) fails when an instructions_per_newton_step or"
    echo "# instructions_per_cycle figure rises more than 3% above this file. A change that raises"
    echo "# this baseline on purpose must say why in its commit message."
    echo "# Made with:"
    toolchain
    echo "# loop figure value"
    cat "$now"
  } >"$baseline"
  echo "wrote $baseline" >&2
  cat "$baseline"
  exit 0
fi

if ! [ -f "$baseline" ]; then
  echo "instructions.sh: no baseline $baseline; write it with tools/instructions.sh --update" >&2
  exit 2
fi
if [ "$(grep -E '^# (rustc|valgrind|glibc|cpu):' "$baseline")" != "$(toolchain)" ]; then
  echo "note: this run's toolchain differs from the baseline's; the counts may differ by that alone:" >&2
  diff <(grep -E '^# (rustc|valgrind|glibc|cpu):' "$baseline") <(toolchain) | sed -n 's/^\([<>]\)/  \1/p' >&2 || true
fi
echo "== instructions against $baseline (callgrind files in $out)"
status=0
"$bin" compare "$baseline" "$now" || status=$?
exit "$status"
