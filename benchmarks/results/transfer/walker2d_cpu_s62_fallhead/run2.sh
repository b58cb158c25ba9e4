# Session 62, after run.sh: PPO seed 13 with and without the head, side by
# side (this host's data differ from session 55's, so this is a new fit).
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
H=$(cd "$(dirname "$0")" && pwd); D=/tmp/w2d62
C="--robot walker2d --work-dir $D/w --fit-epochs 6 --seed 1 --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20 --fall-penalty 35 --out-dir $H/res"
cd /tmp
$PY $B $C --label mopo_fall35 --ppo-seed 13 > $H/base_p13.log 2>&1 &
$PY $B $C --fall-head --label mopo_fall35_fallhead --ppo-seed 13 > $H/head_p13.log 2>&1 &
wait
