"""Random-rollout datasets: the robot moves at random, we record what it feels.

``collect`` steps ``num_envs`` copies of a robot in ``vmap``, with ``lax.scan``
over time, uniform random actions in [-1, 1] (independent, as in the paper,
or correlated in time: ``action_correlation``) and an automatic reset when an
episode ends (a fall, or the robot's episode length). The result is a
:class:`Dataset` of per-env streams; every (S_t, A_t, S_{t+1}) tuple and every
length-n window that does not cross a reset can be drawn from it.

Datasets save to one ``.npz`` file (no pickle) with their metadata, and load
back with checks that give a clear error for a truncated file, another robot
or another sensor layout.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import tempfile
import time
import zipfile
from typing import Any, Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np

FORMAT = 'zsl_jax.dataset/1'
_ARRAYS = ('obs', 'actions', 'next_obs', 'dones', 'terminated')


@dataclasses.dataclass(frozen=True)
class Dataset:
  """Random-rollout trajectories of one robot.

  Row ``e`` is env ``e``'s stream of ``T`` transitions. Where ``dones[e, t]``
  is set, the episode ended after transition ``t`` and ``obs[e, t + 1]`` is a
  fresh reset; otherwise ``obs[e, t + 1] == next_obs[e, t]``.

  Attributes:
    obs: [E, T, D] float32 sensor state S_t.
    actions: [E, T, A] float32 action A_t in [-1, 1].
    next_obs: [E, T, D] float32 sensor state S_{t+1} that A_t led to.
    dones: [E, T] bool, the episode ended after this transition.
    terminated: [E, T] bool, it ended by a fall (not by the time limit).
    meta: robot, sensor names, seed, counts, versions (JSON-serialisable).
  """

  obs: np.ndarray
  actions: np.ndarray
  next_obs: np.ndarray
  dones: np.ndarray
  terminated: np.ndarray
  meta: dict[str, Any]

  # -- sizes ------------------------------------------------------------------
  @property
  def robot(self) -> str:
    return self.meta['robot']

  @property
  def sensor_names(self) -> tuple[str, ...]:
    return tuple(self.meta['sensor_names'])

  @property
  def velocity_frame(self) -> str:
    """'world' or 'heading': the frame of the horizontal velocities, read
    from the sensor names (files older than the ``velocity_frame`` meta key
    have them too)."""
    from zsl_jax import envs  # imported lazily, as _check does
    return envs.velocity_frame(self.sensor_names)

  @property
  def num_envs(self) -> int:
    return self.obs.shape[0]

  @property
  def steps_per_env(self) -> int:
    return self.obs.shape[1]

  @property
  def num_tuples(self) -> int:
    return self.num_envs * self.steps_per_env

  @property
  def num_episodes(self) -> int:
    """Episodes begun in the data (finished ones plus each row's last)."""
    return int(self.dones[:, :-1].sum()) + self.num_envs

  @property
  def state_size(self) -> int:
    return self.obs.shape[-1]

  @property
  def action_size(self) -> int:
    return self.actions.shape[-1]

  # -- sampling ---------------------------------------------------------------
  def tuples(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All (S_t [N, D], A_t [N, A], S_{t+1} [N, D]) tuples, N = E * T."""
    d, a = self.state_size, self.action_size
    return (self.obs.reshape(-1, d), self.actions.reshape(-1, a),
            self.next_obs.reshape(-1, d))

  def window_starts(self, n: int = 100) -> np.ndarray:
    """Every (env, t) where n transitions from t stay in one episode.

    A window of transitions t .. t + n - 1 may end an episode at its last
    transition (its target ``next_obs`` is still that episode's), but no
    earlier one.

    Args:
      n: window length in transitions.

    Returns:
      [M, 2] int32 array of (env, t) starts, in row-major order.
    """
    if n < 1:
      raise ValueError(f'window length must be positive, got {n}')
    e, t = self.dones.shape
    if n > t:
      return np.zeros((0, 2), np.int32)
    # ends[e, t] = number of episode ends among transitions < t.
    ends = np.concatenate(
        [np.zeros((e, 1), np.int64), np.cumsum(self.dones, axis=1)], axis=1)
    starts = np.arange(t - n + 1)
    inside = ends[:, starts + n - 1] - ends[:, starts] == 0
    env_idx, t_idx = np.nonzero(inside)
    return np.stack([env_idx, t_idx], axis=1).astype(np.int32)

  def windows(self, starts: np.ndarray, n: int = 100):
    """Gathers windows (numpy); see :func:`gather_windows` for the jax one.

    Args:
      starts: [B, 2] (env, t) starts from :meth:`window_starts`.
      n: window length.

    Returns:
      (states0 [B, D], actions [B, n, A], targets [B, n, D]).
    """
    out = gather_windows(self.obs, self.actions, self.next_obs,
                         jnp.asarray(starts), n)
    return tuple(np.asarray(x) for x in out)

  def split(self, num_val_envs: int | None = None, *, val_fraction: float =
            0.05, seed: int = 0) -> tuple['Dataset', 'Dataset']:
    """Splits by trajectory: whole env streams go to train or validation.

    No episode is shared between the two parts, so validation windows are
    unseen trajectories.

    Args:
      num_val_envs: rows for validation; default ``round(val_fraction * E)``,
        at least 1.
      val_fraction: used when ``num_val_envs`` is None.
      seed: which rows go to validation.

    Returns:
      (train, validation) datasets.
    """
    if self.num_envs < 2:
      raise ValueError('a split needs at least 2 envs (rows) in the dataset')
    if num_val_envs is None:
      num_val_envs = max(1, int(round(val_fraction * self.num_envs)))
    if not 0 < num_val_envs < self.num_envs:
      raise ValueError(
          f'num_val_envs must be in [1, {self.num_envs - 1}], got '
          f'{num_val_envs}')
    perm = np.random.default_rng(seed).permutation(self.num_envs)
    val_rows, train_rows = np.sort(perm[:num_val_envs]), np.sort(
        perm[num_val_envs:])
    return self.select(train_rows, 'train'), self.select(val_rows, 'val')

  def select(self, rows: np.ndarray, part: str | None = None) -> 'Dataset':
    """The dataset of some env rows only."""
    meta = dict(self.meta, num_envs=len(rows),
                num_tuples=len(rows) * self.steps_per_env)
    if part is not None:
      meta['part'] = part
    return Dataset(*(getattr(self, k)[rows] for k in _ARRAYS), meta=meta)

  def fingerprint(self) -> str:
    """A short hash of the data, to tie a model checkpoint to its dataset."""
    import hashlib
    h = hashlib.sha256()
    for k in _ARRAYS:
      h.update(np.ascontiguousarray(getattr(self, k)).tobytes())
    return h.hexdigest()[:16]

  # -- files ------------------------------------------------------------------
  def save(self, path: str, *, force: bool = False) -> str:
    """Writes one ``.npz`` file atomically (no half-written file on Ctrl-C).

    Args:
      path: output file; ``.npz`` is appended if missing.
      force: overwrite an existing file.

    Returns:
      The path written.
    """
    if not path.endswith('.npz'):
      path += '.npz'
    if os.path.exists(path) and not force:
      raise FileExistsError(f'{path} exists; pass force=True (--force) to '
                            'overwrite it')
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    meta = dict(self.meta, format=FORMAT)
    fd, tmp = tempfile.mkstemp(suffix='.npz.tmp', dir=folder)
    try:
      with os.fdopen(fd, 'wb') as f:
        np.savez(f, meta=np.array(json.dumps(meta)),
                 **{k: getattr(self, k) for k in _ARRAYS})
      os.replace(tmp, path)
    except BaseException:
      if os.path.exists(tmp):
        os.unlink(tmp)
      raise
    return path


def concatenate(datasets: Sequence[Dataset]) -> Dataset:
  """One dataset of the rows of several (e.g. random data and a policy's).

  The parts must be of one robot and sensor layout, with as many steps per
  row (collect the second with ``num_steps = num_envs * steps_per_env`` of
  the first). Rows stay whole streams, so :meth:`Dataset.split` still keeps
  episodes out of validation, and a window never joins two parts.

  Args:
    datasets: the parts, [E_i, T, ...] each.

  Returns:
    [sum E_i, T, ...]; its meta is the first part's with the counts summed,
    the parts' ``actions`` joined, and ``parts``: each part's rows, seed,
    actions and fingerprint (a part that was itself joined contributes its
    own parts, so a refit loop's file lists every collection).

  Raises:
    ValueError: no parts, or parts of other robots, sensors, action sizes,
      steps per row or physics steps (``dt``, where both parts record it).
  """
  datasets = list(datasets)
  if not datasets:
    raise ValueError('concatenate needs at least one dataset')
  first = datasets[0]
  for i, ds in enumerate(datasets[1:], 1):
    for what, a, b in (
        ('robot', first.robot, ds.robot),
        ('sensor names', first.sensor_names, ds.sensor_names),
        ('action size', first.action_size, ds.action_size),
        ('steps per row', first.steps_per_env, ds.steps_per_env),
        ('dt', first.meta.get('dt'), ds.meta.get('dt'))):
      if a != b and not (what == 'dt' and None in (a, b)):  # dt: if known
        raise ValueError(f'dataset {i} has {what} {b!r}, dataset 0 {a!r}')
  arrays = {k: np.concatenate([getattr(ds, k) for ds in datasets], axis=0)
            for k in _ARRAYS}
  parts = []
  for ds in datasets:  # a joined part lists its own parts, not itself
    parts.extend(ds.meta.get('parts') or [{
        'num_envs': ds.num_envs, 'seed': ds.meta.get('seed'),
        'actions': ds.meta.get('actions'), 'fingerprint': ds.fingerprint()}])
  e = arrays['obs'].shape[0]
  meta = dict(first.meta, num_envs=int(e),
              num_tuples=int(e * first.steps_per_env),
              actions=' + '.join(dict.fromkeys(
                  str(p['actions']) for p in parts)),
              collect_seconds=float(sum(ds.meta.get('collect_seconds', 0.0)
                                        for ds in datasets)),
              parts=parts)
  meta.pop('part', None)
  return Dataset(**arrays, meta=meta)


def gather_windows(obs, actions, next_obs, starts, n: int):
  """Pure-jax window gather, usable inside a jitted training step.

  Args:
    obs: [E, T, D] states.
    actions: [E, T, A] actions.
    next_obs: [E, T, D] next states.
    starts: [B, 2] int (env, t) starts.
    n: window length (static).

  Returns:
    (states0 [B, D], actions [B, n, A], targets [B, n, D]).
  """
  obs, actions, next_obs = (jnp.asarray(x) for x in (obs, actions, next_obs))

  def one(start):
    e, t = start[0], start[1]
    s0 = obs[e, t]
    acts = jax.lax.dynamic_slice_in_dim(actions[e], t, n, axis=0)
    targets = jax.lax.dynamic_slice_in_dim(next_obs[e], t, n, axis=0)
    return s0, acts, targets

  return jax.vmap(one)(jnp.asarray(starts))


def load(path: str, *, robot: str | None = None) -> Dataset:
  """Loads a dataset and checks it.

  Args:
    path: a file written by :meth:`Dataset.save`.
    robot: if given, the robot the data must be of.

  Returns:
    The dataset.

  Raises:
    FileNotFoundError: no such file.
    ValueError: the file is truncated or not a dataset, is of another robot,
      or its sensor layout differs from this version's robot.
  """
  if not os.path.exists(path):
    raise FileNotFoundError(f'no dataset at {path}')
  try:
    with np.load(path, allow_pickle=False) as f:
      missing = [k for k in ('meta',) + _ARRAYS if k not in f.files]
      if missing:
        raise ValueError(f'{path} is not a zsl_jax dataset (missing '
                         f'{", ".join(missing)})')
      meta = json.loads(str(f['meta']))
      arrays = {k: f[k] for k in _ARRAYS}
  except (zipfile.BadZipFile, EOFError, OSError, json.JSONDecodeError) as e:
    raise ValueError(f'{path} is truncated or corrupt ({e})') from None
  if meta.get('format') != FORMAT:
    raise ValueError(f'{path} has format {meta.get("format")!r}; expected '
                     f'{FORMAT!r}')
  ds = Dataset(**arrays, meta=meta)
  _check(ds, path, robot)
  return ds


def _check(ds: Dataset, path: str, robot: str | None) -> None:
  from zsl_jax import envs
  if robot is not None and ds.robot != robot:
    raise ValueError(f'{path} holds {ds.robot} data, not {robot}')
  if ds.robot not in envs.ROBOTS:
    raise ValueError(f'{path} is of unknown robot {ds.robot!r}')
  # The names say the velocity frame; a world-frame spec would then list
  # the heading frame's names as the mismatch to fix.
  spec = envs.sensor_spec(ds.robot, ds.velocity_frame)
  spec.require(path, ds.robot, ds.sensor_names, 'collect the data again')
  e, t, d = ds.obs.shape
  shapes = {'actions': (e, t, ds.meta['action_size']), 'next_obs': (e, t, d),
            'dones': (e, t), 'terminated': (e, t)}
  for k, shape in shapes.items():
    if getattr(ds, k).shape != shape:
      raise ValueError(f'{path}: {k} has shape {getattr(ds, k).shape}, '
                       f'expected {shape}')
  if d != spec.size:
    raise ValueError(f'{path}: states have {d} dims, {ds.robot} has '
                     f'{spec.size}')


def versions() -> dict[str, str]:
  """Versions of the packages that shape the data."""
  from importlib import metadata
  out = {}
  for name in ('zsl-jax', 'jax', 'jaxlib', 'mujoco', 'mujoco-mjx', 'brax'):
    try:
      out[name] = metadata.version(name)
    except metadata.PackageNotFoundError:
      out[name] = 'not installed'
  return out


def where_run() -> dict[str, str]:
  """Where this process computes: ``device`` (the first device's kind, e.g.
  ``'NVIDIA H100 80GB HBM3'`` or ``'cpu'``), ``backend`` (``'gpu'``,
  ``'cpu'``) and ``xla_deterministic`` (whether XLA_FLAGS asks for
  deterministic GPU kernels: only then does a GPU run repeat; see
  ``zsl_jax.determinism``) and ``xla_flags`` (the XLA_FLAGS the process
  ran under, '' when unset: a timing under other flags, e.g. without XLA's
  command buffers, is another figure). Every benchmark records it beside
  its figures."""
  from zsl_jax import determinism
  return {'device': str(jax.devices()[0].device_kind),
          'backend': jax.default_backend(),
          'xla_deterministic': determinism.enabled(),
          'xla_flags': os.environ.get('XLA_FLAGS', '')}


def make_collect_fn(env, num_envs: int, block: int, reset_every: int,
                    action_correlation: float | Sequence[float] = 0.0,
                    policy=None):
  """Builds a jitted function that advances ``num_envs`` envs ``block`` steps.

  Random actions (see :func:`random_actions`), or a policy's, auto-reset on
  termination or time limit. Fresh reset states are drawn once every
  ``reset_every`` steps (an MJX reset costs about a physics step, so drawing
  one every step would cost up to a fifth of the rollout); an env that ends
  twice within one such stretch starts from the same fresh state twice,
  which is harmless for a random dataset.

  Args:
    env: a robot env (brax contract, unbatched).
    num_envs: E.
    block: steps per call; a multiple of ``reset_every``.
    reset_every: steps between fresh reset draws.
    action_correlation: rho of the actions' AR(1) process (0: independent),
      or a list of rhos dealt out over the envs in turn (see
      :func:`env_correlations`).
    policy: a :class:`zsl_jax.policy.train.Policy` whose stochastic actions
      (PPO's sampling, not its mean) replace the random ones; its params
      are constants of the compiled function.

  Returns:
    ``fn(state, t, rng, noise) -> (state, t, noise, record)`` with ``record``
    a dict of [E, block, ...] arrays; ``t`` is each env's step count in its
    episode and ``noise`` [E, A] the action process's state (start it from
    :func:`initial_action_noise`).
  """
  rho = env_correlations(action_correlation, num_envs)
  rho = rho if rho.any() else 0.0  # all independent: the paper's draw
  episode_length = env.episode_length
  reset = jax.vmap(env.reset)
  step = jax.vmap(env.step)
  num_chunks = block // reset_every

  def act(key, obs, noise):
    if policy is None:
      return random_actions(key, noise, rho)
    keys = jax.random.split(key, num_envs)
    return jax.vmap(lambda o, k: policy.apply(policy.params, o, k, False))(
        obs, keys), noise

  def one_step(carry, key):
    state, t, noise, fresh = carry
    action, noise = act(key, state.obs, noise)
    nxt = step(state, action)
    t = t + 1
    terminated = nxt.done > 0
    done = terminated | (t >= episode_length)
    record = {'obs': state.obs, 'actions': action, 'next_obs': nxt.obs,
              'dones': done, 'terminated': terminated}

    def pick(new, old):
      mask = done.reshape(done.shape + (1,) * (old.ndim - 1))
      return jnp.where(mask, new, old)

    state = jax.tree_util.tree_map(pick, fresh, nxt)
    return (state, jnp.where(done, 0, t), noise, fresh), record

  def chunk(carry, key):
    state, t, noise = carry
    key_reset, key_steps = jax.random.split(key)
    fresh = reset(jax.random.split(key_reset, num_envs))
    (state, t, noise, _), record = jax.lax.scan(
        one_step, (state, t, noise, fresh),
        jax.random.split(key_steps, reset_every))
    return (state, t, noise), record

  @jax.jit
  def fn(state, t, rng, noise):
    (state, t, noise), record = jax.lax.scan(
        chunk, (state, t, noise), jax.random.split(rng, num_chunks))
    # [chunks, reset_every, E, ...] -> [E, block, ...]
    record = jax.tree_util.tree_map(
        lambda x: jnp.moveaxis(x.reshape((block,) + x.shape[2:]), 0, 1),
        record)
    return state, t, noise, record

  return fn


def describe_correlation(action_correlation) -> str:
  values = np.atleast_1d(np.asarray(action_correlation, np.float64))
  if not values.any():
    return 'independent'
  return ('AR(1) copula, rho ' + ' / '.join(f'{v:g}' for v in values) +
          (' over the envs in turn' if values.size > 1 else ''))


def env_correlations(action_correlation: float | Sequence[float],
                     num_envs: int) -> np.ndarray:
  """Each env's rho: [E] float32, a sequence's values dealt out in turn.

  Raises:
    ValueError: a value outside [0, 1), or an empty sequence.
  """
  values = np.atleast_1d(np.asarray(action_correlation, np.float64))
  if values.ndim != 1 or values.size == 0:
    raise ValueError('action_correlation must be a number or a non-empty '
                     f'list of numbers, got {action_correlation!r}')
  bad = values[~((values >= 0.0) & (values < 1.0))]
  if bad.size:
    raise ValueError(f'action_correlation must be in [0, 1), got {bad[0]:g}')
  return values[np.arange(num_envs) % values.size].astype(np.float32)


def initial_action_noise(rng: jax.Array, num_envs: int, action_size: int,
                         action_correlation: float | Sequence[float] = 0.0
                         ) -> jax.Array:
  """The action process's state at the start: [E, A], its stationary law."""
  if not env_correlations(action_correlation, num_envs).any():
    return jnp.zeros((num_envs, action_size), jnp.float32)
  return jax.random.normal(rng, (num_envs, action_size), jnp.float32)


def random_actions(key: jax.Array, noise: jax.Array, rho
                   ) -> tuple[jax.Array, jax.Array]:
  """One step of the random action process.

  Every action is uniform on [-1, 1], as in the paper. With ``rho > 0`` the
  actions are correlated in time (a Gaussian copula): a latent AR(1)
  ``z_t = rho z_{t-1} + sqrt(1 - rho^2) eps_t``, eps ~ N(0, 1), mapped
  through the normal CDF, ``a_t = erf(z_t / sqrt 2)``. The marginal law of
  each action is unchanged; only its memory grows (about ``1 / (1 - rho)``
  steps), so the data also holds the sustained pushes a policy makes, which
  independent draws almost never do.

  Args:
    key: PRNG key of this step.
    noise: [E, A] latent z_{t-1} (ignored when rho is 0.0).
    rho: the Python float 0.0 (the paper's independent draws), or the
      correlation of consecutive latents, a scalar or [E] array in [0, 1)
      (an env with rho 0 then draws independent uniform actions too).

  Returns:
    (actions [E, A] in [-1, 1], the new latent [E, A]).
  """
  if isinstance(rho, float) and rho == 0.0:  # the paper's draw, bit for bit
    return jax.random.uniform(key, noise.shape, minval=-1.0,
                              maxval=1.0), noise
  rho = jnp.asarray(rho, noise.dtype)
  rho = rho.reshape(rho.shape + (1,) * (noise.ndim - rho.ndim))  # [E, 1]
  eps = jax.random.normal(key, noise.shape, noise.dtype)
  z = rho * noise + jnp.sqrt(1.0 - rho * rho) * eps
  return jax.scipy.special.erf(z / np.sqrt(2.0)), z


def collect(robot: str, num_steps: int, num_envs: int = 100, seed: int = 0, *,
            block: int = 100, reset_every: int = 10,
            action_correlation: float | Sequence[float] = 0.0,
            policy=None,
            progress: bool | Callable[[int, int], None] = False,
            devices=None, **env_kwargs) -> Dataset:
  """Collects random-action rollouts of a robot (or a policy's).

  Args:
    robot: robot name.
    num_steps: total transitions wanted; rounded up to a whole number of
      ``reset_every`` steps per env.
    num_envs: envs stepped in parallel (the rows of the dataset).
    seed: random seed (reset noise and actions).
    block: steps per jitted call; a progress update follows each call.
    reset_every: steps between fresh reset draws (see make_collect_fn).
    action_correlation: 0 for the paper's independent uniform actions; rho
      in (0, 1) for uniform actions correlated over ~1 / (1 - rho) steps
      (see :func:`random_actions`); a list (e.g. ``(0, 0.9)``) deals its
      values out over the envs in turn, a mixture of both kinds of data.
    policy: a trained policy (a ``Policy``, ``PolicyArtifact`` or saved
      folder) to act instead of the random draws: the robot then goes where
      that policy drives it, with PPO's own exploration noise (its sampled,
      not its mean, action), which random actions rarely reach (MBPO's
      data; :func:`concatenate` joins it to a random dataset for a refit).
      Its sensors must be the robot's; its velocity frame is the default.
    progress: True for a tqdm bar, or a callable ``(done_steps, total)``.
    devices: devices to spread the envs over (default: all local ones); the
      envs are split over them when there are several and ``num_envs``
      divides by their count (see :mod:`zsl_jax.sharding`), and the data is
      the same as on one device.
    **env_kwargs: passed to ``envs.make`` (e.g. ``n_frames``, or
      ``velocity_frame='heading'``, whose sensor names the data then carries
      to the self-model and the policy).

  Returns:
    The dataset, with ``E = num_envs`` rows of ``T >= num_steps / E`` steps.
  """
  from zsl_jax import envs
  for name, value in (('num_steps', num_steps), ('num_envs', num_envs),
                      ('block', block), ('reset_every', reset_every)):
    if not isinstance(value, (int, np.integer)) or value <= 0:
      raise ValueError(f'{name} must be a positive integer, got {value!r}')
  source = None
  # task 'walk' in both branches: its falls end the data's episodes
  if policy is None:
    env = envs.make(robot, task='walk', **env_kwargs)
  else:
    # lazily: the policy package imports this module
    from zsl_jax.policy.train import as_policy, env_for_policy
    if action_correlation not in (0, 0.0):
      raise ValueError('action_correlation applies to random actions, not '
                       'to a policy\'s')
    source = policy if isinstance(policy, str) else None
    policy = as_policy(policy)
    env = env_for_policy(policy, robot, 'walk',
                         'collect with a policy of this robot and frame',
                         **env_kwargs)
  steps_per_env = math.ceil(num_steps / num_envs / reset_every) * reset_every
  block = min(max(reset_every, block // reset_every * reset_every),
              steps_per_env)
  fn = make_collect_fn(env, num_envs, block, reset_every, action_correlation,
                       policy)

  rng = jax.random.PRNGKey(seed)
  rng, key = jax.random.split(rng)
  state = jax.jit(jax.vmap(env.reset))(jax.random.split(key, num_envs))
  t = jnp.zeros((num_envs,), jnp.int32)
  # Its own stream (fold_in), so the uniform case draws what it always did.
  noise = initial_action_noise(jax.random.fold_in(key, 1), num_envs,
                               env.action_size, action_correlation)
  # Several devices: envs split over them; jit propagates the sharding from
  # the state through the rollout (random draws are the same either way).
  from zsl_jax import sharding
  mesh = sharding.mesh_for(num_envs, devices)
  if mesh is not None:
    state, t, noise = sharding.shard_batch((state, t, noise), mesh)
  elif devices is not None:
    state, t, noise = jax.device_put((state, t, noise), list(devices)[0])
  bar = None
  if progress is True:
    from tqdm.auto import tqdm
    bar = tqdm(total=steps_per_env * num_envs, unit='step', unit_scale=True,
               desc=f'collect {robot}')
  records, done_steps, start = [], 0, time.perf_counter()
  for i in range(math.ceil(steps_per_env / block)):
    state, t, noise, record = fn(state, t, jax.random.fold_in(rng, i), noise)
    records.append(jax.device_get(record))
    done_steps += block * num_envs
    if bar is not None:
      bar.update(block * num_envs)
    elif callable(progress):
      progress(min(done_steps, steps_per_env * num_envs),
               steps_per_env * num_envs)
  if bar is not None:
    bar.close()
  seconds = time.perf_counter() - start
  arrays = {k: np.concatenate([r[k] for r in records], axis=1)[:, :steps_per_env]
            for k in _ARRAYS}
  arrays['obs'] = arrays['obs'].astype(np.float32)
  arrays['next_obs'] = arrays['next_obs'].astype(np.float32)
  arrays['actions'] = arrays['actions'].astype(np.float32)
  meta = {
      'robot': env.robot.name, 'sensor_names': list(env.spec.names),
      'action_size': env.action_size, 'seed': int(seed),
      'num_envs': int(num_envs), 'steps_per_env': int(steps_per_env),
      'num_tuples': int(num_envs * steps_per_env), 'dt': env.dt,
      'episode_length': env.episode_length, 'n_frames': env.robot.n_frames,
      'velocity_frame': env.robot.velocity_frame,
      'termination': 'falls and time limit', 'reset_every': reset_every,
      'actions': ('uniform [-1, 1], ' + describe_correlation(
          action_correlation) if policy is None else
                  f'policy ({policy.task}, sampled)'),
      'policy': None if policy is None else {'task': policy.task,
                                             'path': source},
      'action_correlation': np.asarray(action_correlation,
                                       np.float64).tolist(),
      'collect_seconds': seconds, 'versions': versions(),
  }
  return Dataset(**arrays, meta=meta)


def window_mask(dones, starts, n: int):
  """Which steps of each window belong to the window's first episode.

  For windows allowed to run past an episode's end (robots whose random
  episodes are shorter than n), step i is valid up to and including the first
  done transition; later steps belong to the next episode and must be masked
  out of a sequence loss.

  Args:
    dones: [E, T] bool episode-end flags.
    starts: [B, 2] int (env, t) starts with t + n <= T.
    n: window length (static).

  Returns:
    [B, n] bool mask.
  """
  dones = jnp.asarray(dones)

  def one(start):
    d = jax.lax.dynamic_slice_in_dim(dones[start[0]], start[1], n, axis=0)
    # Ends strictly before step i: step i is valid while that count is 0.
    before = jnp.cumsum(d) - d
    return before == 0

  return jax.vmap(one)(jnp.asarray(starts))
