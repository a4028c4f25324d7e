#!/usr/bin/env bash
# Compares this checkout's `mpc bench` with an older build's, in one run: builds REV's `mpc` in a
# temporary git worktree (its own target directory), then runs both benches alternately, ROUNDS
# times each (old, new, old, new, ...), and prints each round's generated-solver median, p99 and
# Newton steps, and the ratio new / old of the medians (median over the rounds, with its range).
#
#   tools/bench-against.sh REV [ROUNDS] [-- BENCH ARGS...]
#
# Default ROUNDS 5 and bench arguments `--horizons 20 --steps 150` (the seed's loop). Both builds
# run with their own defaults: the point is what a user of each gets. The machine is shared and
# noisy; the alternation puts both under the same load, and the ratio is what to read.
#
# The old build's worktree and target directory stay in $BENCH_AGAINST_DIR (default
# $TMPDIR/mpc-bench-against), so that the next run against the same REV builds nothing; the
# worktree is registered in this repository (`git worktree list`): remove it with
# `git worktree remove --force <dir>` and the directory with `rm -rf`.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
rev="${1:?usage: tools/bench-against.sh REV [ROUNDS] [-- BENCH ARGS...]}"
shift
rounds=5
if [ $# -gt 0 ] && [ "$1" != "--" ]; then
  rounds="$1"
  shift
fi
if [ $# -gt 0 ] && [ "$1" = "--" ]; then shift; fi
bench_args=("$@")
if [ ${#bench_args[@]} -eq 0 ]; then bench_args=(--horizons 20 --steps 150); fi

old_sha="$(git -C "$here" rev-parse --verify "$rev^{commit}")"
work="${BENCH_AGAINST_DIR:-${TMPDIR:-/tmp}/mpc-bench-against}"
tree="$work/tree-$old_sha"
target="$work/target"
mkdir -p "$work"
if [ ! -d "$tree" ]; then
  git -C "$here" worktree add --detach "$tree" "$old_sha" >/dev/null
fi
echo "== building $rev ($old_sha) in $tree" >&2
(cd "$tree" && CARGO_TARGET_DIR="$target" cargo build --release --locked -q -p mpc-cli)
echo "== building this checkout ($(git -C "$here" rev-parse --short HEAD))" >&2
(cd "$here" && cargo build --release --locked -q -p mpc-cli)
old_bin="$target/release/mpc"
new_bin="${CARGO_TARGET_DIR:-$here/target}/release/mpc"

# The generated solver's row of the first horizon: median, p99 (or p90 on builds without p99),
# Newton median and max.
row() {
  (cd "$1" && "$2" bench "${bench_args[@]}" 2>/dev/null) | awk '
    $3 == "generated" && !done {
      n = NF; it_max = $(n - 1); it_med = $(n - 2)
      print $4, $(n - 4), it_med, it_max; done = 1
    }'
}

printf '%-6s %-5s %10s %10s %8s %8s\n' round build median_ms tail_ms newton newton_max
ratios=()
for r in $(seq 1 "$rounds"); do
  read -r om ot oi ox < <(row "$tree" "$old_bin")
  read -r nm nt ni nx < <(row "$here" "$new_bin")
  printf '%-6s %-5s %10s %10s %8s %8s\n' "$r" old "$om" "$ot" "$oi" "$ox"
  printf '%-6s %-5s %10s %10s %8s %8s\n' "$r" new "$nm" "$nt" "$ni" "$nx"
  ratios+=("$(awk -v a="$nm" -v b="$om" 'BEGIN { printf "%.3f", a / b }')")
done
printf '%s\n' "${ratios[@]}" | sort -n | awk '
  { v[NR] = $1 }
  END { printf "new/old median ratio: %.3f (range %.3f to %.3f over %d rounds)\n", v[int((NR + 1) / 2)], v[1], v[NR], NR }'
