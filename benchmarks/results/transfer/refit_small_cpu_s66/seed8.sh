#!/usr/bin/env bash
# A second fit seed for round 1 and its control (session 68): the same two
# datasets as run.sh's round 1 (21,000 random tuples + 10,000 of round 0
# seed 1's standing policy) and control.sh's (+ 10,000 more random), each
# refit with fit seed 8 instead of 7, PPO seeds 1, 11 and 12 in each. Does
# the policy's data beat random data on a second fit, or was fit 7 a draw?
#   bash seed8.sh   (after run.sh and control.sh; about 60 min on 2 CPU cores)
set -e
FIT_SEED=8 . "$(dirname "$0")/common.sh"
cd /tmp
mkdir -p $D/seed8_round1 $D/seed8_control
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/w1_s8 --data $M/merged.npz --out-dir $D/seed8_round1 --label refit_penalty15_k3_ds_h20 --ppo-seed $p > $D/seed8_round1/p$p.log 2>&1
done
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/wc_s8 --data $M/merged_rand.npz --out-dir $D/seed8_control --label rand31k_penalty15_k3_ds_h20 --ppo-seed $p > $D/seed8_control/p$p.log 2>&1
done
