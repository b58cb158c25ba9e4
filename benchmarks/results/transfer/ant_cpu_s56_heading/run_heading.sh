set -x
C="--robot ant --work-dir /tmp/anth/w --option single --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading"
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py
PY=${PY:-python}
$PY $B $C --prepare --seed 1 > prep.log 2>&1
for pair in "1 11" "12 13" "14"; do
  for p in $pair; do
    $PY $B $C --seed 1 --ppo-seed $p --label n25_heading --out-dir /tmp/anth/w/res > ppo$p.log 2>&1 &
  done
  wait
done
echo done > done
