#!/usr/bin/env bash
# Criterion's derivative and control-step benchmarks at another commit and at the working tree, run in
# alternation so that both see the same machine load. Prints the median of each run.
#
#   bench/compare.sh COMMIT [ROUNDS]      # e.g. bench/compare.sh 6ea23d7 3
set -euo pipefail
old=${1:?usage: bench/compare.sh COMMIT [ROUNDS]}
rounds=${2:-3}
root=$(cd "$(dirname "$0")/.." && pwd)
tmp=$(mktemp -d)
git -C "$root" worktree add -q --detach "$tmp/tree" "$old"
trap 'git -C "$root" worktree remove --force "$tmp/tree"; rm -rf "$tmp"' EXIT

medians() {
    # criterion prints "name  time: [low median high]", the name alone on a line when it is long.
    (cd "$1" && cargo bench -q --bench step -- 'derivative$|control_step_10_substeps' 2>/dev/null) |
        awk '/^[a-z_]+/ { name = $1 } /time:/ { sub(/.*\[/, ""); print "  " name ": " $3 " " $4 }'
}
for r in $(seq "$rounds"); do
    echo "round $r, $old:"
    medians "$tmp/tree"
    echo "round $r, working tree:"
    medians "$root"
done
