# Issue 7: a third CPU fit (seed 3) of session 57's ant heading-frame protocol,
# the MOPO-style setting with the fall cost, with and without the fall head.
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
C="--robot ant --work-dir /tmp/anth3/w --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 3 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir /tmp/anth3/res"
cd /tmp
mkdir -p /tmp/anth3/w/data && cp -n /tmp/anth/w/data/ant_heading.npz /tmp/anth3/w/data/  # fits 1 and 2 data (the same seed-0 collect)
$PY $B $C --label mopo_fall35_n25_heading > /tmp/anth3/base_p3.log 2>&1   # fits the K = 3 ensemble
( $PY $B $C --fall-head --label mopo_fall35_fallhead2_n25_heading > /tmp/anth3/head_p3.log 2>&1
  for p in 11 12; do $PY $B $C --fall-head --label mopo_fall35_fallhead2_n25_heading --ppo-seed $p > /tmp/anth3/head_p$p.log 2>&1; done ) &
for p in 11 12; do $PY $B $C --label mopo_fall35_n25_heading --ppo-seed $p > /tmp/anth3/base_p$p.log 2>&1; done
wait
echo done > /tmp/anth3/done
