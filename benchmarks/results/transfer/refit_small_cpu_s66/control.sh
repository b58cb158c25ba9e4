# The control for run.sh's round 1: the same 21,000 random tuples plus
# 10,000 more *random* ones, collected exactly as the policy's were (10 rows
# of 1,000 steps, 200-step episodes from resets, collection seed 1), fit and
# PPO'd as round 1 was. Round 1 walked where round 0 did not; this says
# whether the policy's data or just 10,000 more tuples did it.
#   bash control.sh   (about 30 min on 2 CPU cores, after run.sh)
set -e
. "$(dirname "$0")/common.sh"
cd /tmp
[ -e $M/rand10k.npz ] || $ZSL collect --robot halfcheetah --steps 10000 --envs 10 --episode-length 200 --seed 1 --out $M/rand10k.npz --no-progress
[ -e $M/merged_rand.npz ] || $ZSL merge $M/r21k.npz $M/rand10k.npz --out $M/merged_rand.npz
mkdir -p $D/control
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/wc --data $M/merged_rand.npz --out-dir $D/control --label rand31k_penalty15_k3_ds_h20 --ppo-seed $p > $D/control/p$p.log 2>&1
done
