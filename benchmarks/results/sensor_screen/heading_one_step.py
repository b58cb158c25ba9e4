"""Session 56's one-step probe (ad hoc, untested; kept to reproduce RESULTS):
is ant's base velocity more predictable one step ahead in the heading's
frame (vel_fwd, vel_side) than in world axes (vel_x, vel_y)? One random
dataset with sensor_screen.py's extra sensors (105 rows of 1,000 steps, data
seed 0; the heading turns the world velocity, so both frames are the same
motion), a 3 x 512 ReLU MLP on the normalised one-step change, 4,000 Adam
steps of 1,024 tuples (cosine from 1e-3), rows e % 21 == 0 held out, with
and without the gyroscope as an input (and target). Prints the held-out MSE
of the normalised next state per base column, beside "stays" (S_t held).
CPU, about 40 s a variant.

  python benchmarks/results/sensor_screen/heading_one_step.py 4000   # collects to /tmp/probe first
"""
import os, sys, time, numpy as np, jax, jax.numpy as jnp, optax
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), '..', '..'))
import sensor_screen as ss
ss.install_extra_sensors("ant")
from zsl_jax import data as data_lib
import os
path = '/tmp/probe/ant_extra.npz'
if not os.path.exists(path):
  os.makedirs(os.path.dirname(path), exist_ok=True)
  data_lib.collect('ant', 105 * 1000, num_envs=105, seed=0).save(path)
ds = data_lib.load(path, robot='ant')
names = list(ds.sensor_names)
obs, nxt, act = [np.asarray(a, np.float32) for a in (ds.obs, ds.next_obs, ds.actions)]
E = obs.shape[0]
def col(a, n): return a[..., names.index(n)]
paper = [n for n in names if n not in ss.EXTRA]
def feats(a, frame, gyro):
  X = np.stack([col(a, n) for n in paper], -1)
  if frame == 'heading':
    s, c = col(a, 'sin_yaw'), col(a, 'cos_yaw'); vx, vy = col(a, 'vel_x'), col(a, 'vel_y')
    X[..., paper.index('vel_x')] = c * vx + s * vy; X[..., paper.index('vel_y')] = -s * vx + c * vy
  if gyro:
    X = np.concatenate([X, np.stack([col(a, n) for n in ss.GYRO], -1)], -1)
  return X
val = np.arange(E) % 21 == 0
steps = int(sys.argv[1]) if len(sys.argv) > 1 else 4000
for frame, gyro in (('world', False), ('heading', False), ('world', True), ('heading', True)):
  X, Y = feats(obs, frame, gyro), feats(nxt, frame, gyro)
  D = X.shape[-1]
  mu, sd = X[~val].reshape(-1, D).mean(0), X[~val].reshape(-1, D).std(0) + 1e-6
  Xn, Yn = (X - mu) / sd, (Y - mu) / sd
  Ztr = np.concatenate([Xn, act], -1)[~val].reshape(-1, D + act.shape[-1]); Ttr = (Yn - Xn)[~val].reshape(-1, D)
  Zv = np.concatenate([Xn, act], -1)[val].reshape(-1, D + act.shape[-1]); Tv = (Yn - Xn)[val].reshape(-1, D)
  key = jax.random.PRNGKey(0)
  sizes = [Ztr.shape[1], 512, 512, 512, D]
  params = []
  for i in range(4):
    key, k = jax.random.split(key)
    params.append((jax.random.normal(k, (sizes[i], sizes[i+1])) / np.sqrt(sizes[i]), jnp.zeros(sizes[i+1])))
  def f(p, z):
    for w, b in p[:-1]: z = jax.nn.relu(z @ w + b)
    return z @ p[-1][0] + p[-1][1]
  opt = optax.adam(optax.cosine_decay_schedule(1e-3, steps))
  st = opt.init(params)
  @jax.jit
  def step(p, st, z, t):
    l, g = jax.value_and_grad(lambda p: ((f(p, z) - t) ** 2).mean())(p)
    u, st = opt.update(g, st, p); return optax.apply_updates(p, u), st, l
  rng = np.random.default_rng(0); t0 = time.time()
  for i in range(steps):
    idx = rng.integers(0, len(Ztr), 1024)
    params, st, l = step(params, st, Ztr[idx], Ttr[idx])
  err = np.asarray(((f(params, Zv) - Tv) ** 2).mean(0))
  stays = (Tv ** 2).mean(0)
  out = ' '.join(f'{n} {err[paper.index(n)]:.3f}/{stays[paper.index(n)]:.3f}' for n in ('vel_x', 'vel_y', 'vel_z', 'roll', 'pitch'))
  print(f'{frame:8s} gyro={gyro!s:5s} {time.time()-t0:.0f}s  (mlp/stays) {out}', flush=True)
