# Issue 7, beyond its random-data setting: MBPO's loop, two rounds. Halfcheetah's
# white-noise CPU fit 7 (K = 3, 8 epochs, fit seed 7, cached in /tmp/hcw7/w),
# MOPO-style at penalty 15 (penalty_scale_s64, replay_cpu_s64). Its PPO seed 1
# policy (14.9 m in MJX) collects 10,000 real tuples with its sampled actions
# (10 rows x 1,000 steps, 200-step episodes); they join the 105,000 random
# tuples (115 rows) and the ensemble is fit again from scratch with the same
# settings and seed; PPO from scratch in the refit model, PPO seeds 1, 11, 12.
# Round 2 (below): round 1's three policies collect 10,000 more and the fit and
# PPO run again. cross.py then evaluates rounds 0 and 1's policies under both
# of their models.
#   bash run.sh; python cross.py > cross.md
set -e
# The transfer script beside this checkout; PY and ZSL: the environment's, or
# the ones on PATH.
D=$(cd "$(dirname "$0")" && pwd); B=$(cd "$D/../../.." && pwd)/transfer.py
PY=${PY:-python}; ZSL=${ZSL:-zsl}; M=${M:-/tmp/mb}; mkdir -p $M
C="--robot halfcheetah --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 --option penalty --penalty 15 --dataset-starts 1.0 --ppo episode_length=20"
mkdir -p $D/random $D/refit; cd /tmp
for p in 1 11 12; do   # the random-data fit's runs again (the CPU repeats them to the bit), keeping the policies
  $PY $B $C --work-dir /tmp/hcw7/w --out-dir $D/random --label penalty15_k3_ds_h20 --ppo-seed $p --save-policy $M/pol_p15_s$p > $D/random/p$p.log 2>&1
done
$ZSL collect --robot halfcheetah --steps 10000 --envs 10 --episode-length 200 --policy $M/pol_p15_s1 --seed 1 --out $M/pol10k.npz --no-progress
$ZSL merge /tmp/hcw7/w/data/halfcheetah.npz $M/pol10k.npz --out $M/merged.npz
for p in 1 11 12; do
  $PY $B $C --work-dir $M/w --data $M/merged.npz --out-dir $D/refit --label refit_p15s1_penalty15_k3_ds_h20 --ppo-seed $p --save-policy $M/pol_refit_s$p > $D/refit/p$p.log 2>&1
done
# Round 2: round 1's three policies collect 10,000 more (4 + 3 + 3 rows), joined to round 1's 115 rows.
$ZSL collect --robot halfcheetah --steps 4000 --envs 4 --episode-length 200 --policy $M/pol_refit_s1 --seed 2 --out $M/it2_s1.npz --no-progress
for p in 11 12; do
  $ZSL collect --robot halfcheetah --steps 3000 --envs 3 --episode-length 200 --policy $M/pol_refit_s$p --seed $p --out $M/it2_s$p.npz --no-progress
done
$ZSL merge $M/merged.npz $M/it2_s1.npz $M/it2_s11.npz $M/it2_s12.npz --out $M/merged2.npz
mkdir -p $D/refit2
for p in 1 11 12; do
  $PY $B $C --work-dir $M/w2 --data $M/merged2.npz --out-dir $D/refit2 --label refit2_penalty15_k3_ds_h20 --ppo-seed $p --save-policy $M/pol_refit2_s$p > $D/refit2/p$p.log 2>&1
done
