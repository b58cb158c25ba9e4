# Issue 7: does the model know how fast the trained gaits go, given the real
# actions? The MOPO-style runs of halfcheetah_cpu_s63_penalty_fit7 (white-noise
# CPU fit 7, K = 3, cached in /tmp/hcw7/w) again, now that the MJX evaluation
# records the replay's forward velocity (evaluate.replay_error, session 64).
# The CPU repeats a run to the bit, so MJX's figures are those runs' own.
#   bash run.sh 15 "1 11 12 13"; bash run.sh 15 "14 15 16 17"; bash run.sh 20 "1 11 12 13" ...
#   W=/tmp/hcc7/w CORR="--action-correlation 0,0.9" SUB=correlated bash run.sh 15 "1 11 12 13 14"
#   python table.py > table.md
B=/work/main/benchmarks/transfer.py; PY=/work/venv/bin/python
H=$(cd "$(dirname "$0")" && pwd)/${SUB:-}; mkdir -p $H
C="--robot halfcheetah --work-dir ${W:-/tmp/hcw7/w} --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 ${CORR:-} --out-dir $H"
cd /tmp
for p in $2; do
  $PY $B $C --option penalty --penalty $1 --dataset-starts 1.0 --ppo episode_length=20 --label penalty$1_k3_ds_h20 --ppo-seed $p > $H/mopo$1_p$p.log 2>&1
done
