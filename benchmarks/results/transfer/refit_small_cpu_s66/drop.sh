#!/usr/bin/env bash
# Session 69: is a member stopped at epoch 0 what keeps the loop's policies
# standing? Every fit of the loop whose three PPO seeds stood (round 0, fit
# 7: best epochs 1, 0, 4; round 1's fits 8 and 10: 0, 5, 4 and 0, 5, 3)
# had one. Each fit is trained in again as K = 2 (drop_member.py): once
# without the epoch-0 member, once without a member that trained (the
# last); and as K = 3 with every member at its last epoch (`last`) rather
# than its best on the validation monitor (100-step open loop); the loop's
# flags otherwise (common.sh: MOPO-style, penalty 15), PPO seeds 1, 11, 12,
# MJX evaluation on the same starts. Round 0's pair runs last.
# Session 70 added `last` for every other fit of the loop (round 1's fits 7
# and 9, the control's (cN) fits 7 to 10, round 0): does keeping the last
# epoch cost the fits that had no epoch-0 member? (A run whose JSON exists
# is skipped, so a rerun goes on where it stopped.)
#   bash drop.sh   (after run.sh and refit_seed.sh 8 and 10, whose cached
#                   fits it reads; about 25 min on 2 CPU cores)
set -e
. "$(dirname "$0")/common.sh"
cd /tmp
# name  source fit folder                          data        fit seed  member (or last)  K
while read -r name src data s j k; do
  w=$M/drop_$name; out=$D/drop/$name; mkdir -p $out
  [ -d $w/models/halfcheetah/ensemble_k${k}_s$s ] || $PY $D/drop_member.py $M/$src $j $w/models
  C2=${C/--seed ${FIT_SEED:-7}/--seed $s}; C2=${C2/--members 3/--members $k}
  for p in 1 11 12; do
    # a run already on record keeps its log (transfer.py would skip it and
    # write only that to the log)
    ls $out/transfer_*_ppo${p}_eval*.json > /dev/null 2>&1 && continue
    $PY $B $C2 --penalty 15 --work-dir $w --data $M/$data --out-dir $out --label ${name}_penalty15_k${k}_ds_h20 --ppo-seed $p > $out/p$p.log 2>&1
  done
done <<'LIST'
f8_drop0 w1_s8/models/halfcheetah/ensemble_k3_s8 merged.npz 8 0 2
f8_drop2 w1_s8/models/halfcheetah/ensemble_k3_s8 merged.npz 8 2 2
f10_drop0 w1_s10/models/halfcheetah/ensemble_k3_s10 merged.npz 10 0 2
f10_drop2 w1_s10/models/halfcheetah/ensemble_k3_s10 merged.npz 10 2 2
f8_last w1_s8/models/halfcheetah/ensemble_k3_s8 merged.npz 8 last 3
f10_last w1_s10/models/halfcheetah/ensemble_k3_s10 merged.npz 10 last 3
r0_drop1 w0/models/halfcheetah/ensemble_k3_s7 r21k.npz 7 1 2
r0_drop2 w0/models/halfcheetah/ensemble_k3_s7 r21k.npz 7 2 2
f7_last w1/models/halfcheetah/ensemble_k3_s7 merged.npz 7 last 3
f9_last w1_s9/models/halfcheetah/ensemble_k3_s9 merged.npz 9 last 3
c7_last wc/models/halfcheetah/ensemble_k3_s7 merged_rand.npz 7 last 3
c8_last wc_s8/models/halfcheetah/ensemble_k3_s8 merged_rand.npz 8 last 3
c9_last wc_s9/models/halfcheetah/ensemble_k3_s9 merged_rand.npz 9 last 3
c10_last wc_s10/models/halfcheetah/ensemble_k3_s10 merged_rand.npz 10 last 3
r0_last w0/models/halfcheetah/ensemble_k3_s7 r21k.npz 7 last 3
LIST
