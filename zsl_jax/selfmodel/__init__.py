"""The self-model: corrector and predictor GRUs with a shared decoder.

It learns a robot's sensor dynamics from random-action data and then stands
in for the robot (``zsl_jax.policy`` trains inside it)::

  from zsl_jax.selfmodel import SelfModel, SelfModelConfig, FitConfig, fit
  model, history = fit(train, val, SelfModelConfig(hidden_size=256),
                       FitConfig(max_epochs=50), out_dir='runs/ant/model')
  model = SelfModel.load('runs/ant/model')
  states = model.imagine(states0, actions)      # [B, T, D]
"""

from zsl_jax.selfmodel.model import SelfModel, SelfModelConfig
from zsl_jax.selfmodel.normalizer import Normalizer
from zsl_jax.selfmodel.training import FitConfig, fit
from zsl_jax.selfmodel.evaluation import evaluate

__all__ = ['FitConfig', 'Normalizer', 'SelfModel', 'SelfModelConfig',
           'evaluate', 'fit']
