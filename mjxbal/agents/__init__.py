"""Learners and scripted controllers. They see observations, actions and rewards only,
never an env module, so each serves any env with the reset/step shape."""
from mjxbal.agents import qlearning
from mjxbal.agents.discretise import Discretiser
from mjxbal.agents.qlearning import QLearningConfig

__all__ = ["Discretiser", "QLearningConfig", "qlearning"]
