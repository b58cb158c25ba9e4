"""Random actions: the model's forecast forward velocity vs MJX's, over the
steps before MJX's first fall (so both count the same steps)."""
import sys, jax, jax.numpy as jnp, numpy as np
from zsl_jax import envs
from zsl_jax.selfmodel import load
from zsl_jax.policy.model_env import ModelEnv
model = load(sys.argv[1])
env = envs.make('ant', task='walk', velocity_frame='heading')
menv = ModelEnv(model, 'ant', 'walk')
E_, T = 64, 200
s = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(5), E_))
m = jax.jit(jax.vmap(menv.reset_from))(s.obs, jax.random.split(jax.random.PRNGKey(6), E_))
acts = jax.random.uniform(jax.random.PRNGKey(7), (T, E_, env.action_size), minval=-1, maxval=1)
def roll(step, s0):
  def body(st, a):
    n = step(st, a); return n, (n.done, n.obs, n.reward)
  return jax.lax.scan(body, s0, acts)[1]
dr, orr, rr = jax.jit(lambda s0: roll(jax.vmap(env.step), s0))(s)
dm, om, rm = jax.jit(lambda s0: roll(jax.vmap(menv.step), s0))(m)
d = np.asarray(dr); first = np.where(d.any(0), d.argmax(0), T)
alive = np.arange(T)[:, None] < first[None]
rr, rm = np.asarray(rr), np.asarray(rm)
print(sys.argv[1].split('/')[-2])
print(f'per step before the MJX fall: MJX vel_fwd {rr[alive].mean():+.3f} (abs {np.abs(rr[alive]).mean():.3f}), model {rm[alive].mean():+.3f} (abs {np.abs(rm[alive]).mean():.3f})')
print(f'per-episode sum over those steps: MJX {np.mean([rr[:f, e].sum() for e, f in enumerate(first)]):+.1f}, model {np.mean([rm[:f, e].sum() for e, f in enumerate(first)]):+.1f}')
c = np.corrcoef(rr[alive], rm[alive])[0, 1]; print(f'corr of per-step vel_fwd (MJX, model) {c:.2f}')
