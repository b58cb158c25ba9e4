# Sourced by the sweep scripts here. Sets R (the checkout), O (a scratch
# results folder, tarred into $OUT/NAME.tgz by `finish`), runs from /tmp
# (python -c from a checkout's root would import its tree) and keeps XLA from
# taking the whole GPU, so that several jobs share one card.
set -u
R="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
NAME="${NAME:-$(basename "$0" .sh)}"
O="${O:-/tmp/zsl_$NAME}"
OUT="${OUT:-$O.out}"
mkdir -p "$O" "$OUT"
export XLA_PYTHON_CLIENT_PREALLOCATE=false
# DETERMINISTIC=1: XLA's deterministic GPU kernels. By default a GPU run is
# not bit-reproducible (session 48: the same starts and random actions moved
# the random floor by 0.5 to 1.4 m between runs; session 61: five datasets
# from one data seed). With it (session 62, H200) a collection and a whole
# transfer.py run repeat to the bit, at no measurable cost on one pair of
# halfcheetah runs; off by default here so the sweeps stay comparable with
# the sessions before (the zsl command turns it on by default).
if [ "${DETERMINISTIC:-0}" = 1 ]; then
  export XLA_FLAGS="${XLA_FLAGS:-} --xla_gpu_deterministic_ops=true"
fi
export ZSL_JAX_CACHE="${ZSL_JAX_CACHE:-/tmp/zsl_xla_cache}"
# T0: the call's start. Export it before installing wheels (the install
# takes 30-40 s of the device's 600) so that LIMIT counts from there.
T0=${T0:-$(date +%s)}
cd /tmp
python3 -c "import jax, brax, mujoco, flax, optax, zsl_jax; print('jax', jax.__version__, 'brax', brax.__version__, 'mujoco', mujoco.__version__, 'flax', flax.__version__, 'optax', optax.__version__, 'zsl_jax', zsl_jax.__version__, jax.devices())" > "$O/versions.txt" 2>&1
zsl() { python3 -c 'import sys; from zsl_jax.cli import main; sys.exit(main(sys.argv[1:]))' "$@"; }
elapsed() { echo $(( $(date +%s) - T0 )); }
# Seconds left to this call, at least 1: `timeout 0` would mean no limit at
# all (session 5 lost a whole call's results that way).
left() { local l=$(( ${LIMIT:-540} - $(elapsed) )); echo $(( l > 0 ? l : 1 )); }
# Runs shell commands (where `zsl` may appear) in a child shell cut off at
# the call's LIMIT: `timeout` cannot run a shell function itself.
limited() { timeout $(left) bash -c "$(declare -f zsl); cd /tmp; set -e; $*"; }
# The flags of a sweep's NAME:FLAGS spec (pipelines.sh's VARIANTS,
# transfer.sh's OPTIONS), "+" joining several, as one space-separated line;
# nothing for a bare NAME.
spec_flags() { local s=$1; [ "${s%%:*}" = "$s" ] && return 0; s=${s#*:}; echo "${s//+/ }"; }
pack() {  # pack FILE: $O as a tarball; small: no checkpoints or datasets (16 MiB a file)
  tar czf "$1" --exclude='*.npz' --exclude='checkpoints' \
    --exclude='selfmodel' --exclude='train' --exclude='policy' \
    -C "$(dirname "$O")" "$(basename "$O")" 2>/dev/null
}
# Every SNAPSHOT_S seconds (default 60; 0: none) $O goes to
# $OUT/$NAME.partial.tgz until `finish` writes $NAME.tgz: a call cut off at
# the device's limit or its time budget still brings back the runs that
# ended (session 49 lost one that way). The loop is detached (a subshell's
# child), so the scripts' bare `wait` does not wait for it, and it stops
# when this shell is gone.
_snapshots() {  # checks each second, so it ends within one of this shell
  local main=$1 part="$OUT/$NAME.partial.tgz" t=0
  while sleep 1 && kill -0 "$main" 2>/dev/null && [ ! -e "$OUT/$NAME.tgz" ]; do
    t=$(( t + 1 )); [ $t -lt "$SNAPSHOT_S" ] && continue; t=0
    pack "$part.tmp" && mv -f "$part.tmp" "$part"
    [ -e "$OUT/$NAME.tgz" ] && rm -f "$part"   # finish came while packing
  done
  rm -f "$part.tmp"
}
SNAPSHOT_S=${SNAPSHOT_S:-60}
rm -f "$OUT/$NAME.tgz" "$OUT/$NAME.partial.tgz"
# No inherited stdout: a caller reading this script's output through a pipe
# would otherwise wait for the loop too.
[ "$SNAPSHOT_S" -gt 0 ] && ( _snapshots $$ </dev/null >/dev/null 2>&1 & )
finish() {
  pack "$OUT/$NAME.tgz"
  rm -f "$OUT/$NAME.partial.tgz"
  echo "[$NAME] $(elapsed) s; results in $OUT/$NAME.tgz"
}
