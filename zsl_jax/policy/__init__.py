"""Policies trained inside the self-model, judged on the real robot.

::

  from zsl_jax.policy import ModelEnv, ppo_config, train_policy, evaluate
  env = ModelEnv(SelfModel.load('runs/ant/model'), 'ant', task='walk')
  artifact, history = train_policy(env, ppo_config('ant'), progress=True,
                                   out_dir='runs/ant/policy_walk')
  result = evaluate(artifact, 'ant', 'walk', self_model=env.self_model)
  per_step = forecast(artifact, 'ant', 'walk', ensemble,
                      model_env_options={'member': 'step'})  # model only
  policy = load_policy('runs/ant/policy_walk/policy')  # obs, rng -> action
  real = env_for_policy(policy, 'ant', 'walk')  # the MJX env it runs in
"""

from zsl_jax.policy.config import PPOConfig, ppo_config, small, tiny
from zsl_jax.policy.evaluate import (evaluate, forecast, forecasts,
                                     json_summary)
from zsl_jax.policy.model_env import ModelEnv, initial_states
from zsl_jax.policy.train import (Policy, PolicyArtifact, as_policy,
                                  enable_compilation_cache, env_for_policy,
                                  load_policy, train_policy)

__all__ = ['ModelEnv', 'PPOConfig', 'Policy', 'PolicyArtifact', 'as_policy',
           'enable_compilation_cache', 'env_for_policy', 'evaluate',
           'forecast', 'forecasts',
           'initial_states',
           'json_summary', 'load_policy', 'ppo_config', 'small', 'tiny',
           'train_policy']
