#!/usr/bin/env bash
# The browser test of replay.html (tests/browser/README.md): makes the pages of the reach demo,
# the Fetch demo and the test robot outside the project (each from a directory outside the
# workspace), then checks them in Debian's headless Chromium with playwright-core.
#
#   tests/browser/run.sh [--readme]   # --readme also rewrites docs/img/replay_reach.png
#
# Needs /usr/bin/chromium (`apt-get install chromium`) and `npm ci` in tests/browser; .ci/run does
# both. Uses target/release/mpc (built if missing) and writes into target/replay-test/.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
target="${CARGO_TARGET_DIR:-$root/target}"
mpc="$target/release/mpc"
[ -x "$mpc" ] || cargo build --release -p mpc-cli --manifest-path "$root/Cargo.toml"
out="$target/replay-test"
rm -rf "$out"
mkdir -p "$out/cases"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "== pages (from $work)"
cd "$work"
"$mpc" simulate --scenario reach --out "$out/reach" >"$out/reach.log"
"$mpc" simulate --out "$out/fetch" >"$out/fetch.log"
mkdir bot
cp "$root/tests/outside/testbot.urdf" "$root/tests/outside/robot.yaml" "$root/tests/outside/drive.yaml" bot/
(cd bot && "$mpc" simulate --spec robot.yaml --scenario drive.yaml --out "$out/testbot") >"$out/testbot.log"

cat >"$out/cases/reach.json" <<JSON
{"name": "reach", "page": "$out/reach/replay.html", "spec": "$root/generated/specs/tiago_wb.yaml", "fps": true, "readme": true}
JSON
cat >"$out/cases/fetch.json" <<JSON
{"name": "fetch", "page": "$out/fetch/replay.html", "spec": null}
JSON
cat >"$out/cases/testbot.json" <<JSON
{"name": "testbot", "page": "$out/testbot/replay.html", "spec": null}
JSON

readme=()
if [ "${1:-}" = "--readme" ]; then readme=(--readme "$root/docs/img/replay_reach.png"); fi
echo "== headless Chromium"
node "$here/replay.test.mjs" --mpc "$mpc" --shots "$out/shots" "${readme[@]}" \
  "$out/cases/reach.json" "$out/cases/fetch.json" "$out/cases/testbot.json"
