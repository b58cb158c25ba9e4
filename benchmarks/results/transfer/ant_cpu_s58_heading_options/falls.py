"""Does ant's heading-frame K = 3 ensemble forecast the falls of random
actions? MJX random rollouts from resets vs the model's open loop from the
same starts with the same actions."""
import sys, jax, jax.numpy as jnp, numpy as np
from zsl_jax import envs
from zsl_jax.selfmodel import load
from zsl_jax.policy.model_env import ModelEnv
path = sys.argv[1]
model = load(path)
env = envs.make('ant', task='walk', velocity_frame='heading')
menv = ModelEnv(model, 'ant', 'walk')
E_, T = 64, 200
s = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(5), E_))
m = jax.jit(jax.vmap(menv.reset_from))(s.obs, jax.random.split(jax.random.PRNGKey(6), E_))
acts = jax.random.uniform(jax.random.PRNGKey(7), (T, E_, env.action_size), minval=-1, maxval=1)
def roll(step, s0):
  def body(st, a):
    n = step(st, a)
    return n, (n.done, n.obs)
  return jax.lax.scan(body, s0, acts)[1]
dr, orr = jax.jit(lambda s0: roll(jax.vmap(env.step), s0))(s)
dm, om = jax.jit(lambda s0: roll(jax.vmap(menv.step), s0))(m)
zi = env.spec.index('z')
def first(d):
  d = np.asarray(d); return np.where(d.any(0), d.argmax(0), T)
fr, fm = first(dr), first(dm)
print(path.split('/')[-2])
print(f'MJX  first fall: median {np.median(fr):.0f}, mean {fr.mean():.0f}, none in {T}: {(fr==T).sum()}/{E_}')
print(f'model first fall: median {np.median(fm):.0f}, mean {fm.mean():.0f}, none in {T}: {(fm==T).sum()}/{E_}')
zr, zm = np.asarray(orr[..., zi]), np.asarray(om[..., zi])
for k in (0, 5, 10, 20):
  idx = fr - k
  ok = (fr < T) & (idx >= 0)
  e = np.where(ok)[0]
  print(f'{k:2d} steps before the MJX fall: MJX z {zr[idx[e], e].mean():.3f}, model z {zm[idx[e], e].mean():.3f}  (n={len(e)})')
