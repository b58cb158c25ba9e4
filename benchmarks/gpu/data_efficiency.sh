#!/usr/bin/env bash
# Issue 5: the paper's data-efficiency experiment. Per robot in ROBOTS and
# seed in SEEDS: the real-env PPO baseline and one model-trained run per
# size in SIZES, side by side on one GPU (what they report are returns and
# real steps; their wall times are then not solo figures). Each
# configuration is its own data_efficiency.py process writing its JSON into
# DIR (skipped when it exists, so a cut-off sweep resumes where it stopped
# when DIR is carried to the next call); summarize.py makes the table, the
# plot and a JSON at the end. EXTRA: flags for every model run (e.g.
# "--fit-epochs 40", zsl run's GPU cap; or a variant's, which names its own
# files: "--members 5 --disagreement-penalty 10 --dataset-starts 1.0 --ppo
# episode_length=20 --fit-epochs 12", session 54). BASELINES=0 leaves the baselines
# out: their 16 envs are latency-bound and run on a CPU too (session 8).
# FLAGS: flags for every run, the baselines' included, e.g.
# FLAGS="--velocity-frame heading" (its files are then apart from the world
# frame's, and summarize.py compares each run with its own frame's baseline).
#   ROBOTS=hopper SEEDS="0 1 2" bash benchmarks/gpu/data_efficiency.sh   (TINY=1: CPU)
DIR=${DIR:-$(dirname "$0")/../../runs/data_efficiency}
mkdir -p "$DIR" && DIR=$(cd "$DIR" && pwd) || exit  # before common.sh's cd
source "$(dirname "$0")/common.sh"
ROBOTS=${ROBOTS:-hopper}
SEEDS=${SEEDS:-0}
SIZES=${SIZES:-1000 10000 100000}
X=(); [ "${TINY:-0}" = 1 ] && X=(--tiny) && SIZES=${TINY_SIZES:-2000}
X+=(${FLAGS:-})
de() { timeout $(left) python3 $R/benchmarks/data_efficiency.py --out-dir $DIR "${X[@]}" "$@"; }
for r in $ROBOTS; do
  for s in $SEEDS; do
    [ "${BASELINES:-1}" = 1 ] &&
      de --robot $r --baseline --seed $s > $O/baseline_${r}_s$s.log 2>&1 &
    for n in $SIZES; do
      de --robot $r --tuples $n --seed $s ${EXTRA:-} > $O/model_${r}_n${n}_s$s.log 2>&1 &
    done
  done
done
wait
cp $DIR/*.json $O/ 2>/dev/null
python3 $R/benchmarks/summarize.py $DIR --out $O/table.md --plot $O/data_efficiency.png \
  --json $O/summary.json > $O/summary.log 2>&1
cat $O/table.md 2>/dev/null || tail -5 $O/summary.log
finish
