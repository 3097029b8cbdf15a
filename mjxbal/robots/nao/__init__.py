"""`nao`: the NAO-class humanoid on rounded soles, kept up by its arms: the paper's
ad-hoc controller and its DQN (SPEC section 2)."""
from mjxbal.robots import RobotInfo
from mjxbal.robots.nao.settings import NaoStudySettings, NaoSweepSettings

ROBOT = RobotInfo(name="nao", summary="rounded soles, ad-hoc arm controller and DQN",
                  sweep_settings=NaoSweepSettings, study_settings=NaoStudySettings,
                  has_bench=True)
