# Issue 7: the fall head on the single heading-frame models of fits 1 and 2
# (the paper's method: MJX resets, 200-step model episodes, where a fall
# ends a training episode too). Pairs: the same fits' single-model runs.
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
cd /tmp
for fit in 1 2; do
  W=/tmp/anth/w; [ $fit = 2 ] && W=/tmp/anth2/w
  C="--robot ant --work-dir $W --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed $fit --option single --fall-head --out-dir /tmp/rpen/res --label n25_heading_fallhead2"
  ( for p in "" 11 12; do $PY $B $C ${p:+--ppo-seed $p} > /tmp/rpen/single_f${fit}_p${p:-$fit}.log 2>&1; done ) &
done
wait
echo done > /tmp/rpen/done_single
