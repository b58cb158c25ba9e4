#!/usr/bin/env bash
# Issue 4: zsl run (collect, fit, PPO per task in the model, MJX check) for
# the robots named in ROBOTS, side by side on one GPU.
#   ROBOTS="hopper ant" OUT=... bash benchmarks/gpu/pipelines.sh   (TINY=1: CPU)
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-hopper halfcheetah}
X=(); [ "${TINY:-0}" = 1 ] && X=(--tiny)
for r in $ROBOTS; do
  (timeout $(left) bash -c "$(declare -f zsl); cd /tmp; zsl run --robot $r --tasks ${TASKS:-walk,jump} --out $O/$r --no-progress --force ${X[*]} ${EXTRA:-}" > $O/run_$r.log 2>&1) &
done
wait
for r in $ROBOTS; do
  rm -f $O/$r/data.npz   # the results, not the 100,000 tuples
  echo "== $r"; grep -E "^\[|Error" $O/run_$r.log | tail -6
done
finish
