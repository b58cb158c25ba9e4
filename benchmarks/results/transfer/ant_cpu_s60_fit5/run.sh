# Issue 7: a fifth CPU fit (seed 5) of session 57's ant heading-frame protocol
# (K = 3, 25-step windows, the MOPO-style setting with the fall cost of 35),
# with and without the fall head, whose l2 is now chosen on held-out windows
# (session 59): the GPU queue's head4/head5 line at CPU sizes. DS: the data
# seed (every CPU ant fit of sessions 57 to 59 used 0; the GPU's data differ
# and its policies stood): is the walk one dataset's?
# Session 60 ran `bash run.sh` (DS=0, results here), then
# `DS=1 bash run.sh & DS=2 bash run.sh &` side by side and `DS=3 bash run.sh`
# alone (../ant_cpu_s60_dataseeds/); session 61 `DS=4 bash run.sh` alone.
# DATA: a dataset to fit instead of collecting one. Session 61 ran
# `DATA=/tmp/s61/ant_heading_gpu.npz bash run.sh`: 105,000 tuples the H200
# collected with mjx_version_collect.py (data seed 0; sha256 aba99b22...,
# ../ant_cpu_s61_gpudata/), so the GPU's data on the CPU's fit and PPO;
# then `S=6 DATA=... bash run.sh` (S: the fit seed, 5 unless given).
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}; S=${S:-5}; DS=${DS:-0}
if [ -n "${DATA:-}" ]; then D=/tmp/antg$([ $S = 5 ] || echo _s$S); T=_gpudata; DF="--data $DATA"
elif [ $DS = 0 ]; then D=/tmp/anth$S; T=; DF=; else D=/tmp/antd/d$DS; T=_data$DS; DF=; fi
mkdir -p $D
C="--robot ant $DF --work-dir $D/w --data-seed $DS --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed $S --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir $D/res"
cd /tmp
$PY $B $C --label mopo_fall35_n25_heading$T > $D/base_p$S.log 2>&1   # collects, fits the K = 3 ensemble
( $PY $B $C --fall-head --label mopo_fall35_fallhead_l2_n25_heading$T > $D/head_p$S.log 2>&1
  for p in 11 12; do $PY $B $C --fall-head --label mopo_fall35_fallhead_l2_n25_heading$T --ppo-seed $p > $D/head_p$p.log 2>&1; done ) &
for p in 11 12; do $PY $B $C --label mopo_fall35_n25_heading$T --ppo-seed $p > $D/base_p$p.log 2>&1; done
wait
echo done > $D/done
