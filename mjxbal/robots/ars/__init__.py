"""`ars`: the 70 kg humanoid pushed on the trunk, with and without the arm rotation
strategy learned by tabular Q-learning (SPEC section 1)."""
from mjxbal.robots import RobotInfo
from mjxbal.robots.ars.settings import ArsStudySettings, ArsSweepSettings

ROBOT = RobotInfo(name="ars", summary="humanoid, arm rotation strategy (Q-learning)",
                  sweep_settings=ArsSweepSettings, study_settings=ArsStudySettings,
                  has_bench=True)
