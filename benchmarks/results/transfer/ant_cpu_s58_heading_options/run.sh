# Issue 7: a variant on ant's two CPU heading-frame K = 3 fits of session 57,
# on top of the MOPO-style setting and the fall cost of 35.
# Usage: bash run.sh LABEL FLAGS...; session 58 ran
#   rpen1 --reward-penalty 1 / rpen3 --reward-penalty 3 (an earlier copy of
#   this script with the flag built in), margin03 --fall-margin 0.3,0,
#   fallhead --fall-head (l2 1e-4, the default then), fallhead2 --fall-head
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}; lab=$1; shift
cd /tmp
for fit in 1 2; do
  W=/tmp/anth/w; [ $fit = 2 ] && W=/tmp/anth2/w
  C="--robot ant --work-dir $W --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed $fit --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir /tmp/rpen/res --label mopo_fall35_${lab}_n25_heading"
  ( for p in "" 11 12; do $PY $B $C "$@" ${p:+--ppo-seed $p} > /tmp/rpen/f${fit}_${lab}_p${p:-$fit}.log 2>&1; done ) &
done
wait
echo done > /tmp/rpen/done_$lab
