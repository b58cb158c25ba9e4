# argv: OUT.npz [DATA_SEED (default 0)]: transfer.py's ant heading-frame dataset.
import sys, time, mujoco
from mujoco import mjx
from zsl_jax import data as data_lib
t0 = time.perf_counter()
ds = data_lib.collect('ant', 105 * 1000, num_envs=105, seed=int(sys.argv[2]) if len(sys.argv) > 2 else 0, action_correlation=0.0, velocity_frame='heading')
ds.save(sys.argv[1], force=True)
print(mujoco.__version__, getattr(mjx, '__version__', '?'), ds.num_tuples, time.perf_counter() - t0)
