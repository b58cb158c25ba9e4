# Round 2 of run.sh's loop: round 1's seed 1 policy (16.3 m, at the raw
# penalty 15) collects 10,000 more tuples as round 0's did (10 rows, 200-step
# episodes, collection seed 2); with round 1's 31 rows that makes 41, 2 of
# them validation (1 in 21); fit again from scratch, PPO seeds 1, 11, 12 at
# penalty 15. Session 65's round 2 (from 105,000 random tuples) went shorter
# than its round 1; does it here, from 21,000?
#   bash round2.sh   (about 30 min on 2 CPU cores, after run.sh)
set -e
. "$(dirname "$0")/common.sh"
cd /tmp
[ -e $M/pol10k_r1.npz ] || $ZSL collect --robot halfcheetah --steps 10000 --envs 10 --episode-length 200 --policy $M/pol1_s1 --seed 2 --out $M/pol10k_r1.npz --no-progress
[ -e $M/merged2.npz ] || $ZSL merge $M/merged.npz $M/pol10k_r1.npz --out $M/merged2.npz
mkdir -p $D/round2
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/w2 --data $M/merged2.npz --out-dir $D/round2 --label refit2_penalty15_k3_ds_h20 --ppo-seed $p > $D/round2/p$p.log 2>&1
done
