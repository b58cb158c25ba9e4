#!/usr/bin/env bash
# Session 70: the remedy of drop.sh's `last` rows built in (FitConfig.keep,
# transfer.py --fit-keep last) on a fit seed neither session 69 nor drop.sh
# saw: each arm of the loop (the policy's data, merged.npz; the random-data
# control, merged_rand.npz) fitted with fit seed S as refit_seed.sh does
# (members at their best epoch), then the same fit resumed with keep='last'
# (transfer.py copies its checkpoints, trains nothing) and PPO again on the
# same seeds and MJX starts.
#   bash keep_seed.sh 11   (about an hour on 2 CPU cores)
#   ARMS=round1 bash keep_seed.sh 12   (one arm, about half that)
set -e
S=${1:-11}
FIT_SEED=$S . "$(dirname "$0")/common.sh"
cd /tmp
ARMS=${ARMS:-round1 control}  # ARMS=round1: the policy arm only
for arm in round1:merged.npz:w1_s$S:refit_penalty15_k3_ds_h20 control:merged_rand.npz:wc_s$S:rand31k_penalty15_k3_ds_h20; do
  IFS=: read -r name data w label <<< "$arm"
  [[ " $ARMS " == *" $name "* ]] || continue
  for keep in best last; do
    out=$D/seed${S}_$name; [ $keep = last ] && out=${out}_last
    mkdir -p $out
    for p in 1 11 12; do
      $PY $B $C --penalty 15 --fit-keep $keep --work-dir $M/$w --data $M/$data --out-dir $out --label $label --ppo-seed $p > $out/p$p.log 2>&1
    done
  done
done
