#!/usr/bin/env bash
# Issues 4 and 7: why the zero-shot policies fail on the real robot (session
# 4: every robot's model promised 10-100x what MJX gave) and which option of
# the model env closes the gap. Per robot in ROBOTS (side by side on one GPU):
# collect once and fit the single model (if an option is single), then the
# K = 5 ensemble and its options in the background while the single model's
# options run; PPO walk under each option of OPTIONS; transfer.py's JSON per
# configuration (skipped when it exists), the table at the end.
#   ROBOTS="hopper halfcheetah" OPTIONS="single threshold" bash benchmarks/gpu/transfer.sh
# An option NAME:FLAGS adds flags to it, e.g. "single:--ppo=episode_length=100";
# "+" joins several ("penalty:--dataset-starts=1.0+--ppo=episode_length=20").
# PPO_SEEDS="11 12" trains each option again with those PPO seeds on the same
# fitted models (transfer.py --ppo-seed; the table's rows average them).
# FLAGS go to every transfer.py command, e.g. FLAGS="--velocity-frame heading"
# (its data, models and default labels are then apart from the world frame's).
# PARALLEL=1 runs the ensemble's options side by side on the card instead of
# one after another (session 58's call ran out of time with them in series).
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-hopper halfcheetah ant}
OPTIONS=${OPTIONS:-single single:--action-correlation=0,0.9 threshold dataset_starts}
SEED=${SEED:-0}
X=(--fit-epochs ${FIT_EPOCHS:-40}); [ "${TINY:-0}" = 1 ] && X=(--tiny)
X+=(${FLAGS:-})
W=$O/work
tx() { timeout $(left) python3 $R/benchmarks/transfer.py --work-dir $W --seed $SEED "${X[@]}" "$@"; }
option() {  # robot spec: the option with PPO's seed SEED, then each of PPO_SEEDS
  local r=$1 spec=$2 o=${2%%:*} flags=() label=() name p
  name=$(echo "${spec//--/}" | tr -c 'a-zA-Z0-9_\n' '_')
  if [ "$o" != "$spec" ]; then
    flags=($(spec_flags "$spec")); label=(--label $name)
    flags=("${flags[@]/=/ }")  # --ppo=episode_length=100 -> --ppo episode_length=100
  fi
  tx --robot $r --option $o "${label[@]}" ${flags[@]} > $O/${r}_$name.log 2>&1
  for p in ${PPO_SEEDS:-}; do
    tx --robot $r --option $o "${label[@]}" ${flags[@]} --ppo-seed $p > $O/${r}_${name}_ppo$p.log 2>&1
  done
}
# The single model is fitted only where an option uses it (the first
# --prepare collects the data, the single one if it runs).
single() { [ "${1%%:*}" = single ]; }  # single SPEC: is it the single model's?
SINGLE=0; for spec in $OPTIONS; do single $spec && SINGLE=1; done
for r in $ROBOTS; do
  (
    [ $SINGLE = 1 ] && tx --robot $r --prepare --option single > $O/prep_${r}_single.log 2>&1
    (
      tx --robot $r --prepare --option mean > $O/prep_${r}_mean.log 2>&1
      for spec in $OPTIONS; do
        single $spec && continue
        if [ "${PARALLEL:-0}" = 1 ]; then option $r $spec & else option $r $spec; fi
      done
      wait
    ) &
    for spec in $OPTIONS; do single $spec && option $r $spec; done
    wait
  ) &
done
wait
python3 $R/benchmarks/transfer.py --summary $W/results --out $O/table.md --json $O/summary.json > $O/summary.log 2>&1
cat $O/table.md 2>/dev/null || tail -5 $O/summary.log
rm -rf $W/data $W/models
finish
