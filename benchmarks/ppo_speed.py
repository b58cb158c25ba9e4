"""PPO throughput: the real MJX env, the self-model env and a zero-cost env.

For one robot and task, the same brax PPO settings train in

* ``real``: the MJX robot (``envs.make``);
* ``model``: the self-model env (``ModelEnv``) of ``--model PATH``, or, when
  no model is given, a random-weight GRU-256 self-model
  (``SelfModel.create``) as a stand-in: it costs the same to step as a
  trained one of that size, and the output says which was used;
* ``model_flax``: the same model env with flax's ``nn.GRUCell`` (six gate
  matmuls a step) in place of the package's fused ``GRUCell`` (two): the
  same weights and function, so the pair times the fusion alone;
* ``model_nonet``: the model env around ``NoNetModel``, the self-model's
  interface and hidden-state shapes without its network: everything the
  env does per step (clipping, the finiteness guard, the task's reward and
  fall rule, positions, the auto-reset's carried first state) but the GRU
  and decoder. ``model_nonet`` against ``zero`` is the env's own cost,
  ``model`` against ``model_nonet`` the network's;
* ``model_gemm``: the model env with the fused cell's input projection a
  GEMM whatever its size (``GRU_CELLS['fused_gemm']``, the cell before
  session 52), where the default projects an action of up to 8 features
  elementwise: no GEMM of K = A and no [B, 3H] projection written to
  memory and read back each step;
* ``model_pallas``: the model env with its GRU step one Pallas kernel
  (``GRU_CELLS['pallas']``, ``gru_step.gru_kernel``; a GPU's: elsewhere
  Pallas interprets it), slower than the default on an H100 (session 53);
* ``model_f32``, ``model_tf32``, ``model_bf16``: ``model`` with the
  self-model's products at the float32, TensorFloat-32 or bfloat16 dot
  preset (``AtPrecision``; TF32 needs a GPU): whether JAX's default is
  float32 and what the tensor cores buy;
* ``zero``: a brax Env with the same observation and action sizes whose step
  does next to nothing: the ceiling, PPO's own cost.

Timing is ours, not brax's ``training/sps`` (inflated when
``num_resets_per_eval > 0``): the wall clock between ``train_policy``'s
progress calls, from the second call on (the first training epoch holds the
compile). ``sps_wall`` counts the evaluations between epochs;
``sps_train`` takes brax's own ``eval/walltime`` out, and
``sps_train_intervals`` is that rate over each stretch between progress
calls (``interval_steps`` steps each). ``compile_s`` is the
time to the second progress call beyond what the steady training rate
explains (reset, evaluation and training-epoch compiles plus one
evaluation). ``wall_to_n_s`` is the measured wall clock of the whole
``train_policy`` call, for ``steps`` env steps. ``--repeats N`` runs the
env list N times in the one process, every other time in reverse order
(model, zero, zero, model, ...): a row's ``{a}_over_{b}`` is then the mean
of the N ratios, each from runs side by side, ``{a}_over_{b}_each`` the N
ratios and ``repeats`` every run's timing (``row[env]`` stays the first).
At 16,384 envs three 9-s runs of halfcheetah in one process gave 0.887
to 0.996 of the ceiling, mostly the ceiling's own wobble (RESULTS,
session 72): one short run a cell does not place a robot, and a longer
``--steps`` (25 s timed: 0.932 and 0.927) narrows it more than repeats.

Each PPO training step collects ``--rounds`` unrolls from every env
(``batch_size * num_minibatches = rounds * num_envs``); the rest is
``ppo_config(robot)``, changed alike for every env by ``--ppo KEY=VALUE``
(the issue's own probe: ``--rounds 16 --ppo num_minibatches=32 --ppo
unroll_length=5`` at 4,096 envs is its batch of 2,048 x 32 minibatches,
unroll 5). ``--pipeline`` instead times the whole model-based
pipeline (collect + fit + PPO in the model, as ``data_efficiency.py``) and
real-env PPO with the same PPO settings, stopped at the first evaluation
whose MJX return reaches the model-trained policy's (after step 0); both
report the real steps they used, and real PPO's step-0 return says whether
its untrained policy already scored the target. The model pipeline takes
``data_efficiency.py``'s variant flags (an ensemble, ModelEnv's options,
``--ppo`` overrides of the PPO in the model); real PPO keeps the robot's
settings. ``--velocity-frame heading`` (ant, humanoid) measures the base's
velocity along its heading in the real env, the data and so the model (a
trained ``--model`` brings its own frame).

  python benchmarks/ppo_speed.py --robot hopper --num-envs 256,1024,4096,16384
  python benchmarks/ppo_speed.py --robot ant --num-envs 4096 --steps 50000000 \
      --real-steps 6000000   # a long timed stretch for model / ceiling
  python benchmarks/ppo_speed.py --robot ant --num-envs 4096 --steps 100000000 \
      --envs model,model_flax,zero   # the GRU fusion against the ceiling
  python benchmarks/ppo_speed.py --robot hopper --num-envs 16384 --steps 100000000 \
      --envs model,model_nonet,zero   # where the model env's cost goes
  python benchmarks/ppo_speed.py --robot hopper --num-envs 16384 --steps 100000000 \
      --envs model,model_gemm,zero   # the GRU's input projection
  python benchmarks/ppo_speed.py --robot halfcheetah --num-envs 16384 \
      --steps 100000000 --envs model,zero --repeats 3   # the ratio's spread
  python benchmarks/ppo_speed.py --robot hopper --num-envs 4096 --steps 100000000 \
      --envs model,zero --rounds 16 --ppo num_minibatches=32 \
      --ppo unroll_length=5   # the issue's PPO settings
  python benchmarks/ppo_speed.py --robot hopper --pipeline --tuples 100000
  python benchmarks/ppo_speed.py --robot halfcheetah --pipeline --members 5 \
      --disagreement-penalty 10 --dataset-starts 1.0 --ppo episode_length=20 \
      --fit-epochs 12   # the pipeline in the MOPO-style setting (issue 7)
  python benchmarks/ppo_speed.py --tiny                       # CPU smoke
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import os
import sys
import time
from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from brax.envs import base as brax_base

import zsl_jax  # noqa: F401  (installs the brax compat shim)
from zsl_jax.jsonio import finite, write_json
from zsl_jax.selfmodel import SelfModelConfig

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import data_efficiency as de  # noqa: E402  (the pipeline's stages)

# CPU smoke sizes: tiny() PPO (8 envs, 20-step episodes), the same programs
# as data_efficiency.py --tiny so the tests share MJX compiles.
TINY = dict(num_envs='8', rounds=2, steps=480, num_evals=3, num_eval_envs=4,
            hidden=32)


class ZeroCostEnv(brax_base.Env):
  """An env of a robot's sizes whose reset and step cost ~nothing.

  obs [D] drifts with the action (so nothing is constant-folded away), the
  reward is the mean action, and episodes never end early.
  """

  def __init__(self, real):
    self.robot, self.spec, self.task_name = real.robot, real.spec, \
        real.task_name
    self._obs, self._act = int(real.observation_size), int(real.action_size)
    self._episode_length = int(real.episode_length)

  @property
  def observation_size(self) -> int:
    return self._obs

  @property
  def action_size(self) -> int:
    return self._act

  @property
  def backend(self) -> str:
    return 'zero'

  @property
  def episode_length(self) -> int:
    return self._episode_length

  def reset(self, rng: jax.Array) -> brax_base.State:
    obs = jax.random.uniform(rng, (self._obs,), minval=-0.1, maxval=0.1)
    zero = jnp.zeros((), jnp.float32)
    return brax_base.State(pipeline_state=None, obs=obs, reward=zero,
                           done=zero, metrics={'task_reward': zero})

  def step(self, state: brax_base.State, action: jax.Array) -> brax_base.State:
    reward = jnp.mean(action)
    return state.replace(obs=nudge(state.obs, action), reward=reward,
                         metrics=dict(state.metrics, task_reward=reward))


def nudge(x: jax.Array, action: jax.Array) -> jax.Array:
  """[D] the next state of the cheap envs: ``x`` moved 1 % toward the
  action ([A], repeated to [D]); it depends on the action, so nothing folds
  away."""
  return 0.99 * x + 0.01 * jnp.resize(action, x.shape)


def stand_in_model(robot: str, hidden: int, seed: int = 0,
                   velocity_frame: str = 'world'):
  """A random-weight self-model of a robot (GRU ``hidden``, decoder hidden)
  on its sensor state in ``velocity_frame``."""
  from zsl_jax import envs
  from zsl_jax.selfmodel import SelfModel, SelfModelConfig
  env = envs.make(robot, velocity_frame=velocity_frame)
  cfg = SelfModelConfig(hidden_size=hidden, decoder_layers=(hidden,)).for_data(
      robot, env.spec.names, env.observation_size, env.action_size)
  return SelfModel.create(cfg, jax.random.PRNGKey(seed))


@functools.lru_cache(maxsize=None)
def cell_config(cell: str) -> type:
  """A ``SelfModelConfig`` subclass whose network steps another GRU cell
  (a ``networks.GRU_CELLS`` name); no fields of its own, so that the same
  ``**asdict(config)`` builds it."""

  class Config(SelfModelConfig):
    @property
    def net(self):
      return dataclasses.replace(super().net, gru=cell)

  Config.__name__ = Config.__qualname__ = f'{cell.capitalize()}GRUConfig'
  return dataclasses.dataclass(frozen=True)(Config)


def with_gru_cell(model, cell: str):
  """The same self-model (same weights) computed with another GRU cell."""
  return model.replace(config=cell_config(cell)(**dataclasses.asdict(
      model.config)))


def with_flax_gru(model):
  """The same self-model (same weights) computed with flax's GRU cell."""
  return with_gru_cell(model, 'flax')


# The model's matrix products at these dot presets (``model_tf32`` etc.).
PRECISIONS = {'f32': 'F32_F32_F32', 'tf32': 'TF32_TF32_F32',
              'bf16': 'BF16_BF16_F32'}


class AtPrecision:
  """A self-model whose steps trace their matrix products at a dot preset
  (``jax.default_matmul_precision``), the rest of it delegated: what TF32
  or bfloat16 tensor-core products would buy the model env. Only the
  model's products; the policy's and PPO's keep JAX's default."""

  def __init__(self, model, precision: str):
    self._model, self._preset = model, PRECISIONS[precision]

  def __getattr__(self, name):
    return getattr(self._model, name)

  def observe(self, h, state):
    with jax.default_matmul_precision(self._preset):
      return self._model.observe(h, state)

  def predict(self, h, action):
    with jax.default_matmul_precision(self._preset):
      return self._model.predict(h, action)


class NoNetModel:
  """A ``SelfModel``'s step interface without its network.

  The hidden state is the model's (``{'gru': [H], 'state': [D]}``, so the
  env carries as much state), the corrector stores the observation and the
  prediction is the last state nudged by the action, as ``ZeroCostEnv``
  steps: a ``ModelEnv`` around it runs all of its own per-step work and no
  GRU or decoder. The prediction stays near the real start, so its
  episodes rarely end early (a random-weight GRU's fall at once); brax's
  auto-reset selects between states every step either way.
  """

  def __init__(self, model):
    self.config = model.config  # what ModelEnv checks the robot against
    self._init_hidden = model.init_hidden

  def init_hidden(self, batch_shape: tuple[int, ...] = ()):
    return self._init_hidden(batch_shape)

  def observe(self, h, state: jax.Array):
    return dict(h, state=jnp.asarray(state, jnp.float32))

  def predict(self, h, action: jax.Array):
    nxt = nudge(h['state'], action)
    return dict(h, state=nxt), nxt


ENV_NAMES = ('real', 'model', 'model_flax', 'model_gemm', 'model_pallas',
             'model_nonet', 'model_f32', 'model_tf32', 'model_bf16', 'zero')


# Envs this package times on a GPU only: XLA's CPU has no TF32 products
# (an XLA error), and off a GPU a Pallas kernel runs in its interpreter.
GPU_ONLY_ENVS = ('model_tf32', 'model_pallas')


def runnable_envs(names: Sequence[str] = ENV_NAMES) -> tuple[str, ...]:
  """The ``names`` that this backend steps, or times."""
  cpu = jax.default_backend() == 'cpu'
  return tuple(n for n in names if not (cpu and n in GPU_ONLY_ENVS))


def check_runnable(parser: argparse.ArgumentParser, envs: str) -> None:
  """Exits through ``parser`` if the comma list ``envs`` names an env that
  this backend cannot time (``GPU_ONLY_ENVS`` off a GPU)."""
  gpu_only = [e for e in envs.split(',') if e not in runnable_envs()]
  if gpu_only:
    parser.error(f'--envs {gpu_only} need a GPU (this backend: '
                 f'{jax.default_backend()})')


def check_env_names(parser: argparse.ArgumentParser, envs: str,
                    allowed: Sequence[str], flag: str = '--envs') -> None:
  """Exits through ``parser`` if the comma list ``envs`` (the value of
  ``flag``) names anything outside ``allowed``."""
  unknown = set(envs.split(',')) - set(allowed)
  if unknown:
    parser.error(f'unknown {flag} {sorted(unknown)}; choose from '
                 f'{tuple(allowed)}')


def env_variants(model, robot: str, task: str, real) -> dict[str, Any]:
  """The envs ``--envs`` names, each built when called: ``real`` (the MJX
  env ``real``), ``model``, ``model_flax`` (``model`` with flax's GRU
  cell), ``model_gemm`` (every input projection a GEMM), ``model_pallas``
  (the GRU step as one Pallas kernel, ``GRU_CELLS['pallas']``),
  ``model_nonet`` (the model env without the network), ``model_f32``,
  ``model_tf32``, ``model_bf16`` (its products at those presets) and
  ``zero``."""
  from zsl_jax.policy.model_env import ModelEnv
  return {'real': lambda: real,
          'model': lambda: ModelEnv(model, robot, task),
          'model_flax': lambda: ModelEnv(with_flax_gru(model), robot, task),
          'model_nonet': lambda: ModelEnv(NoNetModel(model), robot, task),
          'model_gemm': lambda: ModelEnv(with_gru_cell(model, 'fused_gemm'),
                                         robot, task),
          'model_pallas': lambda: ModelEnv(with_gru_cell(model, 'pallas'),
                                           robot, task),
          'model_f32': lambda: ModelEnv(AtPrecision(model, 'f32'), robot,
                                        task),
          'model_tf32': lambda: ModelEnv(AtPrecision(model, 'tf32'), robot,
                                         task),
          'model_bf16': lambda: ModelEnv(AtPrecision(model, 'bf16'), robot,
                                         task),
          'zero': lambda: ZeroCostEnv(real)}


# The ratios each row reports, ``{a}_over_{b}``: the first env's training
# rate over the second's, from the same repeat of the same process.
RATIOS = (('model', 'real'), ('model', 'zero'), ('real', 'zero'),
          ('model_flax', 'zero'), ('model', 'model_flax'),
          ('model_nonet', 'zero'), ('model', 'model_nonet'),
          ('model_gemm', 'zero'), ('model', 'model_gemm'),
          ('model_pallas', 'zero'), ('model_pallas', 'model'),
          ('model_f32', 'zero'), ('model_tf32', 'zero'),
          ('model_bf16', 'zero'), ('model_f32', 'model'),
          ('model_tf32', 'model'), ('model_bf16', 'model'))


def timing(rows: list[dict[str, float]], total_s: float) -> dict[str, Any]:
  """Our rates from ``train_policy`` history rows (needs >= 3 rows)."""
  if len(rows) < 3:
    raise ValueError('timing needs >= 3 progress calls (num_evals >= 3)')
  ev = lambda r: r.get('eval/walltime', 0.0)
  steps = rows[-1]['step'] - rows[1]['step']
  wall = rows[-1]['wall_s'] - rows[1]['wall_s']
  eval_s = ev(rows[-1]) - ev(rows[1])
  sps_wall, sps_train = steps / wall, steps / max(wall - eval_s, 1e-9)
  first_steps = rows[1]['step'] - rows[0]['step']
  compile_s = rows[1]['wall_s'] - first_steps / sps_wall
  # The same rate over each stretch between progress calls: whether a run's
  # rate wobbles within it (the card) or only between runs.
  intervals = [(b['step'] - a['step'],
                b['wall_s'] - a['wall_s'] - (ev(b) - ev(a)))
               for a, b in zip(rows[1:-1], rows[2:])]
  return {'steps': int(rows[-1]['step']), 'sps_wall': sps_wall,
          'sps_train': sps_train, 'compile_s': compile_s,
          'wall_to_n_s': total_s, 'timed_steps': int(steps),
          'timed_wall_s': wall, 'timed_eval_s': eval_s,
          'interval_steps': [int(n) for n, _ in intervals],
          'sps_train_intervals': [n / max(t, 1e-9) for n, t in intervals],
          'final_return': finite(rows[-1].get('eval/episode_reward'))}


def speed_config(robot: str, num_envs: int, args, steps: int | None = None):
  from zsl_jax.policy import config as cfg
  base = cfg.tiny(seed=args.seed) if args.tiny else cfg.ppo_config(
      robot, seed=args.seed)
  base = base.replace(**args.ppo_overrides)
  rounds = args.rounds
  if (rounds * num_envs) % base.num_minibatches:
    raise ValueError(f'rounds * num_envs ({rounds} * {num_envs}) must be a '
                     f'multiple of num_minibatches ({base.num_minibatches})')
  c = base.replace(num_envs=num_envs,
                   batch_size=rounds * num_envs // base.num_minibatches,
                   num_evals=args.num_evals, num_eval_envs=args.num_eval_envs)
  # At least one training step per evaluation epoch.
  return c.replace(num_timesteps=max(
      steps or args.steps, (args.num_evals - 1) * c.steps_per_epoch()))


def bench_speed(args, save=lambda rows: None) -> list[dict[str, Any]]:
  from zsl_jax import envs
  from zsl_jax.selfmodel import SelfModel
  if args.model:
    model, model_desc = SelfModel.load(args.model), f'trained: {args.model}'
  else:
    model = stand_in_model(args.robot, args.hidden, args.seed,
                           args.velocity_frame)
    model_desc = (f'random-weight GRU-{args.hidden} stand-in '
                  '(SelfModel.create), not a trained model')
  # A trained model's frame is in its sensor names (the flag is for the
  # stand-in); the real env then measures what the model predicts.
  frame = (envs.velocity_frame(model.config.sensor_names) if args.model
           else args.velocity_frame)
  real = envs.make(args.robot, task=args.task, velocity_frame=frame)
  variants = env_variants(model, args.robot, args.task, real)
  rows = []
  for n in [int(x) for x in args.num_envs.split(',') if x]:
    config = speed_config(args.robot, n, args)
    row: dict[str, Any] = {'num_envs': n, 'model_desc': model_desc,
                           'ppo_config': config.to_json()}
    real_config = config
    if args.real_steps:  # its own budget, recorded beside the others'
      real_config = speed_config(args.robot, n, args, args.real_steps)
      row['real_ppo_config'] = real_config.to_json()
    names = args.envs.split(',')
    repeats = []
    for rep in range(args.repeats):
      # Odd repeats run the envs in reverse (A B, B A, ...), so a drift of
      # the card over the process does not favour the env that runs first.
      runs = {}
      for name in (names if rep % 2 == 0 else names[::-1]):
        hist, _, total = de.train_until(
            variants[name](), real_config if name == 'real' else config, None)
        runs[name] = timing(hist, total)
        print(json.dumps({'num_envs': n, 'env': name, 'repeat': rep,
                          **runs[name]}), file=sys.stderr, flush=True)
      repeats.append(runs)
    row.update(repeats[0])  # each env's first run, as with one repeat
    for a, b in RATIOS:
      if a in row and b in row:
        each = [r[a]['sps_train'] / r[b]['sps_train'] for r in repeats]
        row[f'{a}_over_{b}'] = float(np.mean(each))
        if args.repeats > 1:
          row[f'{a}_over_{b}_each'] = each
    if args.repeats > 1:
      row['repeats'] = repeats
    rows.append(row)
    save(rows)  # a run cut short by a time limit keeps the sizes done
  return rows


def untrained(rows: list[dict[str, float]], target: float | None
              ) -> dict[str, Any]:
  """Real PPO's untrained policy (its step-0 evaluation) against the target.

  The race stops real PPO at its first evaluation *after* step 0 at or
  above the target, so its steps are what training took. Where the
  untrained policy already scores the target, the model pipeline's policy
  is no better than no training, and those steps say nothing of its cost
  (session 55: returns 0.7 and 10 from 1,100 tuples, against 25 to 26 for
  real PPO's untrained policy).

  Returns:
    'untrained_return' (None without a step-0 row) and
    'untrained_reaches_target'.
  """
  ret = None
  if rows and rows[0].get('step') == 0:
    ret = finite(rows[0].get('eval/episode_reward'))
  return {'untrained_return': ret,
          'untrained_reaches_target': bool(
              ret is not None and target is not None and ret >= target)}


def bench_pipeline(args) -> dict[str, Any]:
  from zsl_jax import envs
  # The model pipeline is data_efficiency.py's run (collect, fit, PPO in
  # the model, the MJX check), with the variant's ensemble and options; its
  # wall-clock is the three stages', not the check's.
  rec = de.run_model_config(args.robot, args.task, args.tuples, args.seed,
                            args.tiny, fit_epochs=args.fit_epochs,
                            variant=args.variant,
                            velocity_frame=args.velocity_frame)
  target = rec['mjx_return']
  # Real PPO: the robot's own settings (not the variant's overrides, e.g.
  # short model episodes), evaluated by brax on the check's episode length.
  base = de.model_ppo_config(args.robot, args.seed, args.tiny)
  real_cfg = base.replace(num_timesteps=args.max_real_steps or (
      de.TINY['real_steps'] if args.tiny else 10 * rec['model_steps']),
      num_evals=args.real_evals)
  rows, reached, real_wall = de.train_until(
      envs.make(args.robot, task=args.task,
                velocity_frame=args.velocity_frame), real_cfg, target)
  fit = {k: v for k, v in rec.items() if k not in (
      'model_curve', 'eval', 'ppo_config')}
  return {
      'model_pipeline': {
          'real_steps': rec['real_tuples'],
          'wall_s': rec['collect_s'] + rec['fit_s'] + rec['ppo_s'],
          'collect_s': rec['collect_s'], 'fit_s': rec['fit_s'],
          'ppo_s': rec['ppo_s'], 'eval_s': rec['eval_s'],
          'model_steps': rec['model_steps'], 'mjx_return': target,
          'model_predicted_return': rec['model_predicted_return'],
          'variant': args.variant.to_json(), 'fit': fit,
          'model_curve': rec['model_curve']},
      'real_ppo': {
          'real_steps': int(rows[-1]['step']) if rows else 0,
          'wall_s': real_wall, 'reached': reached,
          'mjx_return': finite(rows[-1].get('eval/episode_reward'))
          if rows else None, 'curve': de.curve(rows),
          'max_real_steps': real_cfg.num_timesteps,
          **untrained(rows, target), 'ppo_config': real_cfg.to_json()},
      'ppo_config': rec['ppo_config']}


def parse(argv=None) -> argparse.Namespace:
  p = argparse.ArgumentParser(description=__doc__,
                              formatter_class=argparse.RawTextHelpFormatter)
  p.add_argument('--robot', default='hopper')
  p.add_argument('--task', default='walk')
  p.add_argument('--model', default=None, help='a fitted self-model folder')
  p.add_argument('--hidden', type=int, default=256,
                 help='stand-in model width when --model is not given')
  p.add_argument('--num-envs', default='256,1024,4096,16384')
  p.add_argument('--envs', default='real,model,zero',
                 help=f'comma list of: {", ".join(ENV_NAMES)}')
  p.add_argument('--steps', type=int, default=1_000_000,
                 help='env steps per run (raised to one training step per '
                 'evaluation epoch at least)')
  p.add_argument('--real-steps', type=int, default=None,
                 help='env steps of the real env only (default --steps): '
                 'the model and zero-cost envs step several times faster, '
                 'so their ratio wants a longer timed stretch than MJX')
  p.add_argument('--rounds', type=int, default=1,
                 help='unrolls per env per PPO training step')
  p.add_argument('--repeats', type=int, default=1,
                 help='run the env list this many times in the process, '
                 'every other time in reverse order; each ratio is the mean '
                 'of its repeats\' (each in {a}_over_{b}_each, every run in '
                 'the row\'s "repeats")')
  p.add_argument('--num-evals', type=int, default=5)
  p.add_argument('--num-eval-envs', type=int, default=16)
  p.add_argument('--seed', type=int, default=0)
  p.add_argument('--pipeline', action='store_true',
                 help='model pipeline against real PPO to the same return')
  p.add_argument('--tuples', type=int, default=100_000,
                 help='--pipeline: random training tuples')
  p.add_argument('--max-real-steps', type=int, default=None,
                 help='--pipeline: cap on real PPO (default 10x model steps)')
  p.add_argument('--real-evals', type=int, default=21,
                 help='--pipeline: evaluations of the real PPO (its stop '
                 'points)')
  p.add_argument('--fit-epochs', type=int, default=None,
                 help='--pipeline: cap the fit at this many epochs (default '
                 'early stopping)')
  p.add_argument('--tiny', action='store_true', help='CPU smoke sizes')
  p.add_argument('--out', default=None, help='JSON output file')
  # The real env's frame, the data's and so the model's.
  from zsl_jax.data_cli import add_velocity_frame_arg
  add_velocity_frame_arg(p)
  # The model pipeline's ensemble and options; --ppo reaches further here.
  de.add_variant_args(p, ppo_help=(
      'override a PPOConfig field (e.g. num_minibatches=32); repeatable. '
      '--pipeline: of the PPO in the model; otherwise of every env\'s PPO '
      'alike'))
  args = p.parse_args(argv)
  args.velocity_frame = de.frame_of(p, args)
  args.variant = de.variant_of(p, args)  # refuses a bad --ppo
  from zsl_jax.policy import config as cfg
  args.ppo_overrides = cfg.parse_overrides(args.ppo)
  if args.repeats < 1:
    p.error(f'--repeats must be at least 1, got {args.repeats}')
  if args.pipeline and args.repeats != 1:
    p.error('--repeats is for the speed runs, not --pipeline')
  if not args.pipeline:
    v = args.variant
    if v.members != 1 or v.env_options or args.fit_epochs:
      p.error('--fit-epochs, --members and the model env options are for '
              '--pipeline')
    # Here --ppo changes every env's PPO alike (e.g. the issue's own
    # settings); the fields this mode sets itself have their own flags.
    taken = {'num_envs': '--num-envs', 'batch_size': '--rounds',
             'num_timesteps': '--steps', 'num_evals': '--num-evals',
             'num_eval_envs': '--num-eval-envs', 'seed': '--seed'}
    for key in args.ppo_overrides:
      if key in taken:
        p.error(f'--ppo {key}: set by {taken[key]} here')
    check_env_names(p, args.envs, ENV_NAMES)
    check_runnable(p, args.envs)
  if args.tiny:
    from zsl_jax.data_cli import fill_defaults
    defaults = fill_defaults(p, args, TINY)
    if args.tuples == defaults.tuples:
      args.tuples = de.TINY['tuples']
    if args.real_evals == defaults.real_evals:
      args.real_evals = de.TINY['num_evals']
  return args


def main(argv=None) -> dict[str, Any]:
  args = parse(argv)
  de.use_compilation_cache()
  from zsl_jax import data as data_lib
  result: dict[str, Any] = {
      'robot': args.robot, 'task': args.task, 'tiny': bool(args.tiny),
      'velocity_frame': args.velocity_frame,
      **data_lib.where_run(), 'versions': data_lib.versions()}
  if args.pipeline:
    result['pipeline'] = r = bench_pipeline(args)
    m, q = r['model_pipeline'], r['real_ppo']
    print(f'\n{args.robot}/{args.task} on {result["device"]}: target MJX '
          f'return {m["mjx_return"]:.4g}')
    print('| run | real steps | wall s | MJX return |\n|---|---:|---:|---:|')
    print(f'| model pipeline (collect {m["collect_s"]:.0f} s + fit '
          f'{m["fit_s"]:.0f} s + PPO {m["ppo_s"]:.0f} s) | '
          f'{m["real_steps"]:,} | {m["wall_s"]:.1f} | {m["mjx_return"]:.4g} |')
    print(f'| real PPO ({"reached" if q["reached"] else "NOT reached, cap"})'
          f' | {q["real_steps"]:,} | {q["wall_s"]:.1f} | '
          f'{q["mjx_return"] if q["mjx_return"] is not None else float("nan"):.4g} |')
    if q['untrained_reaches_target']:
      print(f'(real PPO\'s untrained policy already scored '
            f'{q["untrained_return"]:.4g} at step 0: the model pipeline\'s '
            'policy is no better than no training)')
  else:
    def save(rows):
      if args.out:
        write_json(args.out, dict(result, rows=rows))

    result['rows'] = rows = bench_speed(args, save)
    print(f'\nPPO env steps/s on {result["device"]}, {args.robot}/'
          f'{args.task}; model: {rows[0]["model_desc"] if rows else ""}')
    print('| envs | env | compile s | steps/s (train) | steps/s (wall) | '
          'wall to N s | N |\n|---:|---|---:|---:|---:|---:|---:|')
    for row in rows:
      for rep, runs in enumerate(row.get('repeats', [row])):
        for name in args.envs.split(','):
          t = runs[name]
          print(f'| {row["num_envs"]:,} | {name}'
                f'{f" ({rep + 1})" if "repeats" in row else ""} | '
                f'{t["compile_s"]:.1f} | {t["sps_train"]:,.0f} | '
                f'{t["sps_wall"]:,.0f} | {t["wall_to_n_s"]:.1f} | '
                f'{t["steps"]:,} |')
      print('| | ratios | ' + ', '.join(
          f'{k} {row[k]:.3f}' + (
              f' ({", ".join(f"{x:.3f}" for x in row[k + "_each"])})'
              if k + '_each' in row else '')
          for k in row if '_over_' in k and not k.endswith('_each'))
          + ' | | | | |')
  if args.out:
    write_json(args.out, result)
  return result


if __name__ == '__main__':
  main()
