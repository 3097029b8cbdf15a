"""`hoap2`: the HOAP-2-class free-standing humanoid taught whiteboard cleaning by hand,
balancing with the ankle and hip strategies (SPEC section 5)."""
from mjxbal.robots import RobotInfo
from mjxbal.robots.hoap2.settings import Hoap2StudySettings, Hoap2SweepSettings

ROBOT = RobotInfo(name="hoap2", summary="free-standing humanoid, kinesthetic teaching + "
                  "ankle/hip balance", sweep_settings=Hoap2SweepSettings,
                  study_settings=Hoap2StudySettings, has_bench=True)
