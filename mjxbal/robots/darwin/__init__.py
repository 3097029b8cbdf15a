"""`darwin`: the DARwIn-OP-class humanoid on the coupled-oscillator gait, with a
Q-learned pitch correction for slopes (SPEC section 3)."""
from mjxbal.robots import RobotInfo
from mjxbal.robots.darwin.settings import DarwinStudySettings, DarwinSweepSettings

ROBOT = RobotInfo(name="darwin", summary="kid-size humanoid, gait + Q-learned slope correction",
                  sweep_settings=DarwinSweepSettings, study_settings=DarwinStudySettings,
                  has_bench=True)
