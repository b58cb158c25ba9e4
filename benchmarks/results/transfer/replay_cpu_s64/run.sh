# Issue 7: does the model know how fast the trained gaits go, given the real
# actions? The MOPO-style runs of halfcheetah_cpu_s63_penalty_fit7 (white-noise
# CPU fit 7, K = 3, cached in /tmp/hcw7/w) again, now that the MJX evaluation
# records the replay's forward velocity (evaluate.replay_error, session 64).
# The CPU repeats a run to the bit, so MJX's figures are those runs' own.
#   bash run.sh 15 "1 11 12 13"; bash run.sh 15 "14 15 16 17"; bash run.sh 20 "1 11 12 13" ...
#   W=/tmp/hcc7/w CORR="--action-correlation 0,0.9" SUB=correlated bash run.sh 15 "1 11 12 13 14"
#   python table.py > table.md
# The same runs as halfcheetah_cpu_s63_penalty_fit7's, written here, with no
# --forecasts (the replay is part of every MJX evaluation).
D=$(cd "$(dirname "$0")" && pwd)
OUT_DIR=$D FORECASTS= bash $D/../halfcheetah_cpu_s63_penalty_fit7/run.sh "$@"
