#!/usr/bin/env bash
# Issue 3: benchmarks/fit.py for robots one after another, each alone on the
# card (so windows/s and the time to the plateau are solo figures): collect
# 100,000 random tuples, fit with the default configs, report the open loop
# against the two baselines. Each robot gets an equal share of the seconds
# left to the call (a robot that ends early leaves its rest to the next).
#   ROBOTS="walker2d humanoid" OUT=... bash benchmarks/gpu/fit_solo.sh   (TINY=1: CPU)
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-walker2d humanoid}
X=(); [ "${TINY:-0}" = 1 ] && X=(--tiny)
n=$(echo $ROBOTS | wc -w); i=0
for r in $ROBOTS; do
  t=$(( $(left) / (n - i) )); i=$((i + 1))
  timeout $t python3 $R/benchmarks/fit.py --robot $r "${X[@]}" --verbose \
    --out $O/fit_$r.json > $O/fit_$r.log 2>&1 || echo "[$r] stopped: rc $? after $t s"
  grep -v "^epoch" $O/fit_$r.log | tail -7
done
finish
