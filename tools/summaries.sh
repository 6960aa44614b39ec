#!/usr/bin/env bash
# Run every shipped scenario (scenarios/*.toml that `run` accepts) with the
# given binary and write each summary.json, with the machine-dependent timing
# fields removed, to OUT/<scenario>.json. Compare two trees' behaviour with
#
#   tools/summaries.sh target/release/offload-twin /tmp/before   # old build
#   tools/summaries.sh target/release/offload-twin /tmp/after    # new build
#   diff -r /tmp/before /tmp/after && echo identical
#
# A refactor that is meant to leave the physics alone must give no diff.
# DURATION_S (optional) shortens every run, for a quick check.
set -euo pipefail
bin=${1:?usage: tools/summaries.sh BINARY OUT_DIR}
out=${2:?usage: tools/summaries.sh BINARY OUT_DIR}
cd "$(dirname "$0")/.."
mkdir -p "$out"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
for file in scenarios/*.toml; do
  name=$(basename "$file" .toml)
  extra=()
  [ -n "${DURATION_S:-}" ] && extra=(--duration-s "$DURATION_S")
  if "$bin" check "$file" >/dev/null 2>&1 && grep -q '^\[controller\]' "$file"; then
    if "$bin" run "$file" --out "$work/$name" --no-record "${extra[@]}" >/dev/null 2>"$work/$name.err"; then
      status=ok
    else
      status="exit $?"
    fi
    if [ -f "$work/$name/summary.json" ]; then
      python3 - "$work/$name/summary.json" "$out/$name.json" <<'PY'
import json, sys
timing = {"steps_per_s", "real_time_factor", "wall_time_s", "wall_time_split_s"}
with open(sys.argv[1]) as f:
    summary = json.load(f)
for key in list(summary):
    if key in timing:
        del summary[key]
summary.pop("timing", None)
with open(sys.argv[2], "w") as f:
    json.dump(summary, f, indent=1, sort_keys=True)
    f.write("\n")
PY
    fi
    echo "$name: $status"
  else
    echo "$name: skipped (not a runnable scenario)"
  fi
done
