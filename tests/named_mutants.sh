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
check src/env/config/values.rs '    Ok((lo, hi))' '    Ok((-1.0, -1.0))' keywords
check src/env/config/keywords.rs 'c.disturbances.gusts = int_in' 'int_in' keywords
check src/env/config/keywords.rs 'cone_motor_tau == p' 'cone_motor_tau != p' keywords
check src/env/disturbances.rs 'r \* a.cos()' 'r + a.cos()' keywords
check src/env/disturbances.rs '(t - g.onset)' '(t + g.onset)' keywords
check src/model/dynamics.rs '(ra - rt)' '(ra + rt)' physics
# Survivors of the round-robin sample `--file 'src/env/*.rs' --shard 3/30` (docs/robustness.md).
check src/env/config/keywords.rs 'c.faults.stuck_cones = arms' 'arms' keywords
check src/env/config/keywords.rs 'get: |c| Value::reals(\&c.target)' 'get: |_c| Value::None' keywords
check src/env/config/keywords.rs 'get: |c| Value::text(c.observation.name())' 'get: |_c| Value::None' keywords
check src/env/config/values.rs 'Value::List(items) if items.len() == N =>' 'Value::List(items) if true =>' keywords
check src/env/disturbances.rs '\&\& self.gusts > 0)' '\&\& self.gusts >= 0)' keywords
check src/env/disturbances.rs 'random_range(0.0..=self.wind_max) \* weight' 'random_range(0.0..=self.wind_max) + weight' keywords
check src/env/disturbances.rs 'self.gust_moment_max > 0.0 {' 'self.gust_moment_max == 0.0 {' keywords
check src/env/randomize.rs '.any(|r| \*r > 0.0)' '.any(|r| *r > 0.0) \&\& false' keywords
check src/env/delay.rs 'head % (MAX_DELAY_CONTROL_STEPS + 1)' 'head % (MAX_DELAY_CONTROL_STEPS * 1)' keywords
