# What run.sh, control.sh and round2.sh share, so the three arms run one
# setting: the transfer script, the tools (PY and ZSL: the environment's,
# or the ones on PATH), the scratch folder M and the fit/PPO flags C (fit
# seed FIT_SEED, default 7).
D=$(cd "$(dirname "$0")" && pwd)
B=$(cd "$D/../../.." && pwd)/transfer.py
PY=${PY:-python}; ZSL=${ZSL:-zsl}; M=${M:-/tmp/mbs}; mkdir -p "$M"
C="--robot halfcheetah --eval-seed 0 --fit-epochs 6 --seed ${FIT_SEED:-7} --members 3 --option penalty --dataset-starts 1.0 --ppo episode_length=20"
