#!/usr/bin/env bash
# Old against new bench_sim, interleaved: each round runs the old binary, then the new one, so
# that machine noise hits both alike. Prints "round binary benchmark ms-per-step", one a line.
#   bench/sim_old_new.sh OLD/bench_sim NEW/bench_sim [rounds] [filter]
# Build OLD from the commit to compare against in a separate worktree (scripts/build release).
set -euo pipefail
old="$1" new="$2" rounds="${3:-3}"
filter="${4:-BM_MockExperiment1296x64/|BM_CentreBased/|BM_CentreBasedConfined/}"
for ((r = 1; r <= rounds; ++r)); do
  for side in old new; do
    bin="$old"; [ "$side" = new ] && bin="$new"
    "$bin" --benchmark_filter="$filter" --benchmark_min_time=0.5 --benchmark_format=csv 2>/dev/null |
      grep '^"BM' | awk -F, -v r="$r" -v s="$side" '{gsub(/"/, "", $1); print r, s, $1, $3}'
  done
done
