# Issue 7: the MOPO-style setting (penalty 10, 20-step model episodes from
# dataset states) with one member per episode or per step (MOPO's own draw)
# instead of the members' mean, on models cached on this CPU:
#   hc:  session 59's white-noise halfcheetah fit 7 (K = 3, 8 epochs, fit seed
#        7, eval seed 0; /tmp/hcw7/w). The mean's runs on it:
#        ../halfcheetah_cpu_s59_rho_fit7/white/ (PPO seeds 1, 11, 12) and
#        ../halfcheetah_cpu_s63_penalty_fit7/ (13, 14); 15 to 17 here.
#   hcc: its pair on actions correlated in half the envs (/tmp/hcc7/w; the
#        mean's runs in ../halfcheetah_cpu_s59_rho_fit7/).
#   ant: the heading-frame ant K = 3 fit 5 on data seed 0 with the fall cost
#        of 35 (/tmp/anth5/w; the mean's runs in ../reanchor_cpu_s62/ant_d0/).
#   bash run.sh hc episode "1 11 12 13 14 15 16 17"; bash run.sh hc step "1 11 12 13 14"
#   bash run.sh hc mean "15 16 17"; bash run.sh hcc episode "1 11 12"; bash run.sh ant episode "5 11 12"
B=$(cd "$(dirname "$0")/../../.." && pwd)/transfer.py; PY=${PY:-python}
H=$(cd "$(dirname "$0")" && pwd)
M="--option penalty --member $2 --dataset-starts 1.0 --ppo episode_length=20 --forecasts mean,episode,step"
case $1 in
hc)  C="--robot halfcheetah --work-dir /tmp/hcw7/w --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 --out-dir $H"
     L=penalty10_k3_ds_h20 ;;
hcc) C="--robot halfcheetah --work-dir /tmp/hcc7/w --eval-seed 0 --fit-epochs 8 --seed 7 --members 3 --action-correlation 0,0.9 --out-dir $H/correlated"
     L=penalty10_k3_ds_h20 ;;
ant) C="--robot ant --work-dir /tmp/anth5/w --data-seed 0 --fit-seq-len 25 --fit-epochs 32 --velocity-frame heading --seed 5 --members 3 --fall-penalty 35 --out-dir $H/ant_d0"
     L=mopo_fall35_n25_heading ;;
esac
[ $2 = mean ] || L=${L}_$2
mkdir -p $H/correlated $H/ant_d0; cd /tmp
for p in $3; do
  $PY $B $C $M --label $L --ppo-seed $p > $H/$1_$2_p$p.log 2>&1
done
