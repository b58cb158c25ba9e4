# Issue 7: a fourth CPU fit (seed 4) of session 57's ant heading-frame protocol,
# the MOPO-style setting with the fall cost, with and without the fall head.
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
C="--robot ant --work-dir /tmp/anth4/w --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 4 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir /tmp/anth4/res"
cd /tmp
mkdir -p /tmp/anth4/w/data && cp -n /tmp/anth/w/data/ant_heading.npz /tmp/anth4/w/data/  # fits 1 and 2 data (the same seed-0 collect)
$PY $B $C --label mopo_fall35_n25_heading > /tmp/anth4/base_p4.log 2>&1   # fits the K = 3 ensemble
( $PY $B $C --fall-head --label mopo_fall35_fallhead2_n25_heading > /tmp/anth4/head_p4.log 2>&1
  for p in 11 12; do $PY $B $C --fall-head --label mopo_fall35_fallhead2_n25_heading --ppo-seed $p > /tmp/anth4/head_p$p.log 2>&1; done ) &
for p in 11 12; do $PY $B $C --label mopo_fall35_n25_heading --ppo-seed $p > /tmp/anth4/base_p$p.log 2>&1; done
wait
echo done > /tmp/anth4/done
