#!/usr/bin/env bash
# Another fit seed for round 1 and its control (session 68 ran fit seed 8,
# session 69 seeds 9 and 10): the same two datasets as run.sh's round 1
# (21,000 random tuples + 10,000 of round 0 seed 1's standing policy) and
# control.sh's (+ 10,000 more random), each refit with fit seed S instead
# of 7, PPO seeds 1, 11 and 12 in each. Does the policy's data beat random
# data over more fits, or is which arm walks the fit's draw?
#   bash refit_seed.sh 8   (after run.sh and control.sh; about 60 min per
#                           seed on 2 CPU cores; default seed 8)
set -e
S=${1:-8}
FIT_SEED=$S . "$(dirname "$0")/common.sh"
cd /tmp
mkdir -p $D/seed${S}_round1 $D/seed${S}_control
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/w1_s$S --data $M/merged.npz --out-dir $D/seed${S}_round1 --label refit_penalty15_k3_ds_h20 --ppo-seed $p > $D/seed${S}_round1/p$p.log 2>&1
done
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/wc_s$S --data $M/merged_rand.npz --out-dir $D/seed${S}_control --label rand31k_penalty15_k3_ds_h20 --ppo-seed $p > $D/seed${S}_control/p$p.log 2>&1
done
