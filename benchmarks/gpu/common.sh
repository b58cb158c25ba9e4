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
# the random floor by 0.5 to 1.4 m between runs); this costs speed, so not
# for timings.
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
finish() {  # what comes back is small: no checkpoints or datasets (16 MiB a file)
  tar czf "$OUT/$NAME.tgz" --exclude='*.npz' --exclude='checkpoints' \
    --exclude='selfmodel' --exclude='train' --exclude='policy' \
    -C "$(dirname "$O")" "$(basename "$O")"
  echo "[$NAME] $(elapsed) s; results in $OUT/$NAME.tgz"
}
