"""Session 32's one-step probe (ad hoc, untested; kept to reproduce RESULTS):
can ant's next base state be predicted one step ahead from the paper's 22
columns, and from those plus the gyroscope and heading (with them the
columns hold the whole state but x, y)? A 3 x 512 SiLU MLP on the normalised
one-step change, 20,000 Adam steps of 1,024 tuples (cosine from 1e-3), on
sensor_screen.py's 400,000-tuple data; rows e % 21 == 0 held out. Reports
the held-out MSE of the normalised next state per base column, beside "stays".

  python benchmarks/results/sensor_screen/one_step_mlp.py runs/sensor_screen/data_ant_r420x1000_d0.npz
"""
import sys, numpy as np, jax, jax.numpy as jnp, optax, time
z = np.load(sys.argv[1], allow_pickle=True)
obs, act, nxt = z['obs'], z['actions'], z['next_obs']
import json
names = None
for k in z.files:
  if k not in ('obs', 'actions', 'next_obs', 'dones', 'terminated'):
    try: names = json.loads(str(z[k]))['sensor_names']
    except Exception: pass
if names is None:  # the column names ride in the .npz's JSON metadata
  sys.exit(f'{sys.argv[1]}: no sensor_names in any metadata entry')
E = obs.shape[0]; va_rows = np.arange(E) % 21 == 0
def flat(x, m): return x[m].reshape(-1, x.shape[-1])
Xo, A, Y = [flat(x, ~va_rows) for x in (obs, act, nxt)]
Xv, Av, Yv = [flat(x, va_rows) for x in (obs, act, nxt)]
sd = Y.std(0) + 1e-6
D = 22
def run(cols, label, steps=20000):
  X = np.c_[Xo[:, cols], A]; XV = np.c_[Xv[:, cols], Av]
  xm, xs = X.mean(0), X.std(0) + 1e-6
  X, XV = (X - xm) / xs, (XV - xm) / xs
  T = (Y[:, :D] - Xo[:, :D]) / sd[:D]; TV = (Yv[:, :D] - Xv[:, :D]) / sd[:D]  # normalised delta
  X, T, XV, TV = map(jnp.asarray, (X, T, XV, TV))
  ks = jax.random.split(jax.random.PRNGKey(0), 4); h = 512
  init = lambda k, i, o: jax.random.normal(k, (i, o)) / np.sqrt(i)
  p = [init(ks[0], X.shape[1], h), jnp.zeros(h), init(ks[1], h, h), jnp.zeros(h), init(ks[2], h, h), jnp.zeros(h), init(ks[3], h, D) * .1, jnp.zeros(D)]
  f = lambda p, x: jax.nn.silu(jax.nn.silu(jax.nn.silu(x @ p[0] + p[1]) @ p[2] + p[3]) @ p[4] + p[5]) @ p[6] + p[7]
  opt = optax.adam(optax.cosine_decay_schedule(1e-3, steps)); st = opt.init(p)
  @jax.jit
  def upd(p, st, key):
    i = jax.random.randint(key, (1024,), 0, X.shape[0])
    l, g = jax.value_and_grad(lambda p: jnp.mean((f(p, X[i]) - T[i]) ** 2))(p)
    u, st = opt.update(g, st, p); return optax.apply_updates(p, u), st
  t0 = time.time()
  for j in range(steps): p, st = upd(p, st, jax.random.PRNGKey(j))
  err = np.asarray(((f(p, XV) - TV) ** 2).mean(0))
  base = {n: round(float(err[i]), 3) for i, n in enumerate(names[:D]) if not n.startswith('q')}
  print(f'{label:22s} joints {err[:16].mean():.3f} base {base}  ({time.time()-t0:.0f} s)', flush=True)
stays = ((Yv[:, :D] - Xv[:, :D]) / sd[:D]) ** 2
print('stays'.ljust(22), {n: round(float(stays[:, i].mean()), 3) for i, n in enumerate(names[:D]) if not n.startswith('q')})
run(list(range(22)), 'paper columns')
run(list(range(27)), 'all (Markov) columns')
