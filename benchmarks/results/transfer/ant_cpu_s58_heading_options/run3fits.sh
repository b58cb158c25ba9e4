# Issue 7: an option on all three of ant's heading-frame K = 3 CPU fits
# (seeds 1 to 3), on top of the MOPO-style setting and the fall cost of 35.
# Usage: bash run3fits.sh LABEL FLAGS...
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}; lab=$1; shift
cd /tmp
run_fit() {
  local fit=$1 W=/tmp/anth/w; shift
  [ $fit = 2 ] && W=/tmp/anth2/w; [ $fit = 3 ] && W=/tmp/anth3/w
  C="--robot ant --work-dir $W --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed $fit --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir /tmp/rpen/res --label mopo_fall35_${lab}_n25_heading"
  for p in "" 11 12; do $PY $B $C "$@" ${p:+--ppo-seed $p} > /tmp/rpen/f${fit}_${lab}_p${p:-$fit}.log 2>&1; done
}
( run_fit 1 "$@"; run_fit 3 "$@" ) &
run_fit 2 "$@"
wait
echo done > /tmp/rpen/done_$lab
