"""The hose-deployment task of thesis chapter 5: configuration, state variables, rewards,
initial configurations (Algorithm 5.1) and the Gymnasium environment."""

from hosekit.deploy.config import ACTIONS, REWARD_CODES, STATE_MODELS, TaskConfig
from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.rewards import reward

__all__ = ["ACTIONS", "REWARD_CODES", "STATE_MODELS", "HoseDeployEnv", "TaskConfig", "reward"]
