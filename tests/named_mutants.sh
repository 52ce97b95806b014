#!/bin/bash
# The survivors of earlier cargo-mutants samples (docs/robustness.md, "Mutation testing"), applied one at a
# time to the working tree (whose files here must have no uncommitted change): each must fail the test
# written for it. Usage: tests/named_mutants.sh
cd "$(dirname "$0")/.." || exit 1
check() {  # file, text, its mutation (the first occurrence), test binary
  local file=$1 from=$2 to=$3 test=$4
  sed -i "0,/${from}/s//${to}/" "$file"
  if git diff --quiet -- "$file"; then echo "NOT APPLIED: $file '$from'"; return; fi
  if timeout 600 cargo test -q --profile mutants --test "$test" >/tmp/named_mutant.out 2>&1; then r=MISSED; else r=caught; fi
  echo "$r  $file '$from' -> '$to'  ($test: $(grep -E 'panicked at' /tmp/named_mutant.out | head -1 | cut -c1-80))"
  git checkout -q -- "$file"
}
check src/env/config.rs '    Ok((lo, hi))' '    Ok((-1.0, -1.0))' keywords
check src/env/config.rs '"gusts" => self.disturbances.gusts = int_in(name, v, 0, MAX_GUSTS as i64)?,' '' keywords
check src/env/config.rs 'cone_motor_tau == self' 'cone_motor_tau != self' keywords
check src/env/disturbances.rs 'r \* a.cos()' 'r + a.cos()' keywords
check src/env/disturbances.rs '(t - g.onset)' '(t + g.onset)' keywords
check src/model.rs '(ra - rt)' '(ra + rt)' physics
