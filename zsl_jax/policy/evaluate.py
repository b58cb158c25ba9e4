"""Judges a policy on the real robot (MJX), and against its self-model.

One jitted ``lax.scan`` over time with the episodes in ``vmap``; returns,
heights and paths stop accumulating once an episode is done (the physics
keeps stepping, but its fallen states are masked out). The rollout function
takes the policy params as an argument and a flag for uniform random actions,
so the trained policy and the random floor share one compile.

With a self-model, the same policy is also rolled out open loop in the
model env from the *same* initial states: the gap between the two returns is
the transfer gap (how much the model flattered or wronged the policy).
"""

from __future__ import annotations

import functools
import json
from typing import Any, Mapping

import jax
import jax.numpy as jnp
import numpy as np

from zsl_jax import envs as envs_lib
from zsl_jax.policy.train import as_policy, env_for_policy


def _rollout(env, apply, deterministic, episode_length, params, state, rng,
             use_random, position_fn, metric=None):
  """Rolls [E] episodes from ``state`` for ``episode_length`` steps.

  Returns per-step arrays: rewards [E, T], alive [E, T] (the step counted),
  positions [E, T + 1, 3] frozen after done, z_full [E, T + 1] the height
  even after done (the robot keeps acting: the paper's z figure), obs
  [E, T + 1, D] and actions [E, T, A] (what the policy saw and did), and with
  ``metric`` that step metric [E, T] (0 after done).
  """
  step = jax.vmap(env.step)
  pos0 = jax.vmap(position_fn)(state)

  def body(carry, key):
    state, alive, pos = carry
    k_pol, k_rand = jax.random.split(key)
    keys = jax.random.split(k_pol, state.obs.shape[0])
    act = jax.vmap(lambda o, k: apply(params, o, k, deterministic))(
        state.obs, keys)
    rand = jax.random.uniform(k_rand, act.shape, minval=-1.0, maxval=1.0)
    act = jnp.where(use_random, rand, act)
    nxt = step(state, act)
    new_pos = jax.vmap(position_fn)(nxt)
    pos = jnp.where(alive[:, None], new_pos, pos)
    extra = nxt.metrics[metric] * alive if metric else jnp.zeros(())
    out = (nxt.reward * alive, alive, pos, new_pos[:, 2], extra, nxt.obs, act)
    alive = alive & (nxt.done == 0)
    return (nxt, alive, pos), out

  alive0 = jnp.ones(state.obs.shape[0], bool)
  _, (rewards, alive, pos, z_full, extra, obs, acts) = jax.lax.scan(
      body, (state, alive0, pos0), jax.random.split(rng, episode_length))
  pos = jnp.concatenate([pos0[None], pos], axis=0)
  z_full = jnp.concatenate([pos0[None, :, 2], z_full], axis=0)
  obs = jnp.concatenate([state.obs[None], obs], axis=0)
  out = {'rewards': rewards.T, 'alive': alive.T,
         'positions': jnp.moveaxis(pos, 0, 1), 'z_full': z_full.T,
         'obs': jnp.moveaxis(obs, 0, 1), 'actions': jnp.moveaxis(acts, 0, 1)}
  if metric:
    out[metric] = extra.T
  return out


def _summary(arrays: dict[str, np.ndarray]) -> dict[str, float]:
  r, alive, pos = arrays['rewards'], arrays['alive'], arrays['positions']
  ret = r.sum(axis=1)
  dist = pos[:, -1, 0] - pos[:, 0, 0]
  # Heights while the episode runs (the start, plus each counted step).
  z = pos[:, :, 2]
  mask = np.concatenate([np.ones_like(alive[:, :1]), alive], axis=1)
  zm = np.where(mask, z, np.nan)
  return {'return_mean': float(ret.mean()), 'return_std': float(ret.std()),
          'distance_mean': float(dist.mean()),
          'distance_std': float(dist.std()),
          'height_mean': float(np.nanmean(zm)),
          'height_max': float(np.nanmax(zm)),
          'length_mean': float(alive.sum(axis=1).mean())}


def _setup(policy, robot: str, task: str, episodes: int, seed: int):
  """The policy, the MJX env, the seed's key and its three draws (resets,
  the policy's rollout, the random floor) and the [E] reset states."""
  policy = as_policy(policy)
  env = env_for_policy(policy, robot, task, 'train it again')
  if episodes < 1:
    raise ValueError(f'episodes must be positive, got {episodes}')
  rng = jax.random.PRNGKey(seed)
  keys = jax.random.split(rng, 3)
  state0 = jax.jit(jax.vmap(env.reset))(jax.random.split(keys[0], episodes))
  return policy, env, rng, tuple(keys), state0


def evaluate(policy, robot: str, task: str, episodes: int = 16, seed: int = 0,
             episode_length: int | None = None, self_model=None,
             random_floor: bool = True,
             model_env_options: dict[str, Any] | None = None,
             others: dict[str, Any] | None = None
             ) -> dict[str, Any]:
  """Rolls a policy out in the real MJX env and reports how it did.

  Args:
    policy: a ``Policy``, ``PolicyArtifact`` or a saved policy's path.
    robot: the robot to run it on (must be the one it was trained for).
    task: the task that scores it (any registered task).
    episodes: episodes, run in parallel.
    seed: initial states and sampling.
    episode_length: steps; default the robot's.
    self_model: if given, also the return the self-model (or ensemble)
      predicts for the same policy from the same initial states.
    random_floor: also roll out uniform random actions.
    model_env_options: ``ModelEnv`` keyword options of that prediction
      (e.g. ``{'member': 'episode'}``); default: the model env's defaults
      (an ensemble's mean).
    others: name -> another policy of the robot (e.g. ``{'walk': ...}``),
      rolled out in MJX from the same starts under *this* task's rule, so
      its figures compare with the policy's on equal terms: a jump episode
      ends at the jump height, whichever policy acts (the walk policy's own
      evaluation runs under the walk's rule). Policies of the policy's
      network share its compiled rollout.

  Returns:
    A dict: 'policy' (return, distance = x displacement, mean/max base
    height, length), 'random', 'model' (for an ensemble also
    'disagreement_mean', per counted step), 'transfer_gap' (model return
    minus real return), 'others' (name -> figures, with ``others``) and
    'replay' (:func:`replay_error`: the model's open
    loop error along the policy's real trajectories) where computed,
    settings, and 'arrays' (numpy, not JSON):
    per label, 'xy' [E, T + 1, 2], 'z' [E, T + 1] (both frozen once the
    episode is done), 'z_full' [E, T + 1] (not frozen: the policy acts on
    until T), 'alive' [E, T], 'rewards' [E, T] (``others`` under their
    names; an ensemble's 'model' also 'disagreement' [E, T], 0 once
    done). ``json_summary`` drops the arrays.

  Raises:
    ValueError: the policy is of another robot or sensor layout, the task is
      unknown, or the self-model is of another robot.
  """
  policy, env, rng, (k_reset, k_roll, k_rand), state0 = _setup(
      policy, robot, task, episodes, seed)
  others = {name: as_policy(p) for name, p in (others or {}).items()}
  for name, other in others.items():
    if name in ('policy', 'random', 'model'):
      raise ValueError(f'others: {name!r} names one of the evaluation\'s own '
                       'rollouts; call it something else')
    env.spec.require(f'policy {name!r}', other.robot, other.sensor_names,
                     'train it again')
  T = int(episode_length or env.episode_length)

  real_pos = lambda s: env.base_position(s.pipeline_state)
  run = jax.jit(functools.partial(_rollout, env, policy.apply,
                                  policy.deterministic, T,
                                  position_fn=real_pos))
  results: dict[str, Any] = {'robot': robot, 'task': task,
                             'episodes': int(episodes),
                             'episode_length': T, 'seed': int(seed),
                             'policy_task': policy.task}
  arrays = {}
  # (label, compiled rollout, params, key, uniform random actions): one loop
  # for the policy, the random floor and the other policies.
  rollouts = [('policy', run, policy.params, k_roll, False)]
  if random_floor:
    rollouts.append(('random', run, policy.params, k_rand, True))
  for name, other in others.items():
    # The policy's compiled rollout where the network (so ``apply``) and the
    # sampling mode are the same; its own otherwise.
    same = (other.apply is policy.apply
            and other.deterministic == policy.deterministic)
    rollouts.append((name, run if same else jax.jit(functools.partial(
        _rollout, env, other.apply, other.deterministic, T,
        position_fn=real_pos)), other.params, k_roll, False))
  for label, fn, params, key, use_random in rollouts:
    out = jax.device_get(fn(params, state0, key, jnp.asarray(use_random)))
    arrays[label] = out
    if label in others:
      results.setdefault('others', {})[label] = dict(
          _summary(out), policy_task=others[label].task)
    else:
      results[label] = _summary(out)

  if self_model is not None:
    options = dict(model_env_options or {})
    results['model'], arrays['model'] = _model_rollout(
        policy, robot, task, self_model, options, state0.obs, rng, k_roll, T)
    # A fall head is an object: its record says what it is, not its arrays.
    results['model_env_options'] = {
        k: v.describe() if hasattr(v, 'describe') else v
        for k, v in options.items()}
    results['transfer_gap'] = (results['model']['return_mean']
                               - results['policy']['return_mean'])
    results['replay'] = replay_error(self_model, arrays['policy'],
                                     env.spec.names)

  results['arrays'] = {
      k: {'xy': np.asarray(v['positions'][..., :2]),
          'z': np.asarray(v['positions'][..., 2]),
          'z_full': np.asarray(v['z_full']),
          'alive': np.asarray(v['alive']),
          'rewards': np.asarray(v['rewards']),
          **({'disagreement': np.asarray(v['disagreement'])}
             if 'disagreement' in v else {})} for k, v in arrays.items()}
  return results


def _model_rollout(policy, robot: str, task: str, self_model,
                   options: dict[str, Any], obs0: jax.Array, rng: jax.Array,
                   k_roll: jax.Array, T: int
                   ) -> tuple[dict[str, float], dict[str, np.ndarray]]:
  """The self-model's forecast of ``policy`` from the real starts' obs.

  Returns:
    (its summary, with an ensemble's 'disagreement_mean' per counted step;
    the rollout's arrays). The model's x starts at 0.
  """
  from zsl_jax.policy.model_env import ModelEnv
  menv = ModelEnv(self_model, robot, task, **options)
  # The model env's own draws (members) from a key of their own, so the
  # policy's and the real env's keys stay what they were.
  env_keys = jax.random.split(jax.random.fold_in(rng, 0x40DE), obs0.shape[0])
  mstate0 = jax.jit(jax.vmap(menv.reset_from))(obs0, env_keys)
  metric = 'disagreement' if 'disagreement' in mstate0.metrics else None
  mrun = jax.jit(functools.partial(
      _rollout, menv, policy.apply, policy.deterministic, T,
      position_fn=lambda s: s.pipeline_state.position, metric=metric))
  out = jax.device_get(mrun(policy.params, mstate0, k_roll,
                            jnp.asarray(False)))
  summary = _summary(out)
  if metric:
    summary['disagreement_mean'] = float(
        out[metric].sum() / max(out['alive'].sum(), 1))
  return summary, out


def forecast(policy, robot: str, task: str, self_model, episodes: int = 16,
             seed: int = 0, episode_length: int | None = None,
             model_env_options: dict[str, Any] | None = None
             ) -> dict[str, float]:
  """What the self-model predicts for ``policy``: :func:`evaluate`'s
  'model' figures alone, from the same starts and keys as an ``evaluate``
  of the same seed, episodes and length (so the two compare), without the
  MJX rollouts. E.g. an ensemble's forecast under each member choice.

  Args:
    model_env_options: ``ModelEnv`` options of the forecast (e.g.
      ``{'member': 'step'}``).
  """
  return forecasts(policy, robot, task, self_model,
                   {'': model_env_options}, episodes=episodes, seed=seed,
                   episode_length=episode_length)['']


def forecasts(policy, robot: str, task: str, self_model,
              options: Mapping[str, dict[str, Any] | None],
              episodes: int = 16, seed: int = 0,
              episode_length: int | None = None
              ) -> dict[str, dict[str, float]]:
  """:func:`forecast` under several ``ModelEnv`` options, from one set of
  starts: the MJX env, its jitted reset and the reset draws are made once
  for all of them.

  Args:
    options: name -> ``ModelEnv`` options (e.g. ``{'mean': None, 'step':
      {'member': 'step'}}``).

  Returns:
    name -> that forecast's summary.
  """
  policy, env, rng, (_, k_roll, _), state0 = _setup(policy, robot, task,
                                                   episodes, seed)
  T = int(episode_length or env.episode_length)
  return {name: _model_rollout(policy, robot, task, self_model,
                               dict(opts or {}), state0.obs, rng, k_roll,
                               T)[0]
          for name, opts in options.items()}


REPLAY_HORIZONS = (1, 10, 50, 100)


def replay_error(model, real: dict[str, Any], names,
                 horizons=REPLAY_HORIZONS) -> dict[str, Any]:
  """How wrong the self-model is on the policy's own real trajectories.

  The actions the policy took in MJX are fed open loop to the model from the
  same initial states (an ensemble: its mean), and its predictions are
  compared with the real sensor states the robot went through. On random data
  this is the model's validation error; here it is the error on the states
  the policy drives the robot to, which is where a policy that exploits the
  model makes it wrong (the cause of a transfer gap rather than its size).

  Args:
    model: a SelfModel or EnsembleModel.
    real: the policy's rollout arrays: obs [E, T + 1, D], actions [E, T, A],
      alive [E, T].
    names: the sensor names (per-dimension figures).
    horizons: steps to report.

  Returns:
    {'horizons', 'mse': {h: normalised MSE over the episodes still running
    at step h, or None}, 'episodes': {h: how many}, 'worst_dims_10': the
    three dimensions of largest mean error over steps 1 to 10},
    'forward_velocity': {'name', 'real_mean', 'replay_mean'}: the forward
    velocity (``vel_fwd``, else ``vel_x``) the robot kept over every counted
    step, and the model's replay of it from the same actions (None without
    such a sensor). A walk's return is mostly this velocity, so the two say
    whether the model, given the real actions, knows how fast the gait goes:
    a forecast far from MJX with a replay near it points at the closed loop
    (the policy acting on the model's states), not at the dynamics.
  """
  obs = jnp.asarray(real['obs'], jnp.float32)
  norm = model.normalizer
  s_n = norm.normalize(obs)
  pred_n = jax.jit(model.imagine_normalized)(
      s_n[:, 0], jnp.asarray(real['actions'], jnp.float32))
  err = np.asarray((pred_n - s_n[:, 1:]) ** 2)             # [E, T, D]
  alive = np.asarray(real['alive'], bool)                   # [E, T]
  forward = envs_lib.forward_velocity(names)
  velocity = None
  if forward in names and alive.any():
    i = list(names).index(forward)
    pred = np.asarray(norm.denormalize(pred_n))[..., i]     # [E, T]
    velocity = {'name': forward,
                'real_mean': float(np.asarray(obs)[:, 1:, i][alive].mean()),
                'replay_mean': float(pred[alive].mean())}
  T = err.shape[1]
  mse, count = {}, {}
  for h in horizons:
    if h > T:
      continue
    a = alive[:, h - 1]
    count[str(h)] = int(a.sum())
    mse[str(h)] = float(err[a, h - 1].mean()) if a.any() else None
  early = alive[:, :10]
  per_dim = (err[:, :10][early].mean(axis=0) if early.any()
             else np.full(err.shape[-1], np.nan))
  worst = np.argsort(-np.nan_to_num(per_dim, nan=-1.0))[:3]
  return {'horizons': [int(h) for h in horizons if h <= T], 'mse': mse,
          'episodes': count,
          'worst_dims_10': {names[i]: float(per_dim[i]) for i in worst
                            if np.isfinite(per_dim[i])},
          'forward_velocity': velocity}


def json_summary(result: dict[str, Any]) -> dict[str, Any]:
  """The JSON-serialisable part of an :func:`evaluate` result."""
  out = {k: v for k, v in result.items() if k != 'arrays'}
  json.dumps(out)  # fail here, not when writing summary.json
  return out
