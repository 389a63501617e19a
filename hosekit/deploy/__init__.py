"""The hose-deployment task of thesis chapter 5: settings, state variables, rewards, initial
configurations (Algorithm 5.1) and the Gymnasium environments (one robot, a team), which share
one base environment (:mod:`hosekit.deploy.base`)."""

from hosekit.deploy.env import HoseDeployEnv
from hosekit.deploy.rewards import reward, team_reward
from hosekit.deploy.settings import (
    ACTIONS,
    REWARD_CODES,
    STATE_MODELS,
    TEAM_ACTIONS,
    TEAM_REWARD_CODES,
    TaskConfig,
    TaskSettings,
    TeamConfig,
)
from hosekit.deploy.team import HoseTeamEnv, StateIndex, TabularIndex

__all__ = ["ACTIONS", "REWARD_CODES", "STATE_MODELS", "TEAM_ACTIONS", "TEAM_REWARD_CODES",
           "HoseDeployEnv", "HoseTeamEnv", "StateIndex", "TabularIndex", "TaskConfig",
           "TaskSettings", "TeamConfig", "reward", "team_reward"]
