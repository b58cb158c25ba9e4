# Issue 7, beyond its random-data setting: MBPO's loop from 21,000 random
# tuples, and the penalty rescaled to each fit's own disagreement. Session 65
# (refit_cpu_s65) found that a refit's members disagree 3 to 5 times less
# everywhere, so a fixed penalty of 15 charges the refit's policies 3 to 5
# times less than round 0's did. Here round 1 runs PPO twice in the refit
# model: at the raw penalty 15, and at 15 x u0 / u1, where u is each fit's
# mean disagreement over open loops of the *same* random held-out row
# (scale.py), so both penalties charge the same per unit of "as unsure as on
# random data".
#   bash run.sh   (about 60 to 75 min on 2 CPU cores: an epoch is 25,600 windows whatever the data size, about 4.6 min here)
set -e
. "$(dirname "$0")/common.sh"
cd /tmp
[ -e $M/r21k.npz ] || $ZSL collect --robot halfcheetah --steps 21000 --envs 21 --seed 0 --out $M/r21k.npz --no-progress
mkdir -p $D/round0 $D/round1
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/w0 --data $M/r21k.npz --out-dir $D/round0 --label r21k_penalty15_k3_ds_h20 --ppo-seed $p --save-policy $M/pol0_s$p > $D/round0/p$p.log 2>&1
done
[ -e $M/pol10k.npz ] || $ZSL collect --robot halfcheetah --steps 10000 --envs 10 --episode-length 200 --policy $M/pol0_s1 --seed 1 --out $M/pol10k.npz --no-progress
[ -e $M/merged.npz ] || $ZSL merge $M/r21k.npz $M/pol10k.npz --out $M/merged.npz
# the refit (the first PPO run fits it; the others reuse it), at the raw penalty
for p in 1 11 12; do
  $PY $B $C --penalty 15 --work-dir $M/w1 --data $M/merged.npz --out-dir $D/round1 --label refit_penalty15_k3_ds_h20 --ppo-seed $p --save-policy $M/pol1_s$p > $D/round1/raw_p$p.log 2>&1
done
$PY $D/scale.py $M/r21k.npz $M/w0 $M/w1 > $D/scale.json
P=$($PY -c "import json; print(15 * json.load(open('$D/scale.json'))['ratio'])")
for p in 1 11 12; do
  $PY $B $C --penalty $P --work-dir $M/w1 --data $M/merged.npz --out-dir $D/round1 --label refit_scaled_penalty_k3_ds_h20 --ppo-seed $p --save-policy $M/pol1s_s$p > $D/round1/scaled_p$p.log 2>&1
done
