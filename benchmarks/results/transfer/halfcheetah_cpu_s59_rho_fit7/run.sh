# Issue 7: halfcheetah's MOPO-style setting on a K = 3 CPU fit of data whose
# actions are correlated in time in half the envs (--action-correlation
# 0,0.9), the protocol of session 51's white-noise fit 7 (8 epochs, fit seed
# 7, eval seed 0), with the ensemble's other rollouts' forecasts recorded.
# Session 59 ran `bash run.sh` (results here) and its white-noise pair
# `D=/tmp/hcw7 CORR= bash run.sh` (results in white/).
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}; D=${D:-/tmp/hcc7}
CORR=${CORR---action-correlation 0,0.9}
C="--robot halfcheetah --work-dir $D/w --eval-seed 0 --fit-epochs ${EPOCHS:-8} --seed 7 --members 3 $CORR --forecasts episode,step --out-dir $D/res"
mkdir -p $D; cd /tmp
for p in 1 11 12; do
  $PY $B $C --option penalty --dataset-starts 1.0 --ppo episode_length=20 --label penalty10_k3_ds_h20 --ppo-seed $p > $D/mopo_p$p.log 2>&1
done
echo done > $D/done
