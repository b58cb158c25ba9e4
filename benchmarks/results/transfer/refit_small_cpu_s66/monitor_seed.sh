#!/usr/bin/env bash
# Session 71: the policy arm's fit seed S (merged.npz, as keep_seed.sh)
# fitted again with the best epoch picked on another validation metric
# (FitConfig.monitor MON, transfer.py --fit-monitor; default 'seq', the
# 100-step open loop that kept a member at epoch 0 on fits 8, 10 and 12),
# then PPO on the same seeds and MJX starts. A new fit (the saved best
# epochs are the monitor's), so about 30 minutes on 2 CPU cores.
#   bash monitor_seed.sh 12 loss
# (Session 71 ran it for fit 12 and stopped it after PPO seed 1: under
# 'loss' every member kept epoch 5, the weights equal the `_last` model's
# to the bit, and so did the run.)
set -e
S=${1:-12}; MON=${2:-loss}
FIT_SEED=$S . "$(dirname "$0")/common.sh"
cd /tmp
out=$D/seed${S}_round1_by$MON
mkdir -p $out
for p in 1 11 12; do
  $PY $B $C --penalty 15 --fit-monitor $MON --work-dir $M/w1_s$S --data $M/merged.npz --out-dir $out --label refit_penalty15_k3_ds_h20 --ppo-seed $p > $out/p$p.log 2>&1
done
