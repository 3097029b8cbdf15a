"""`arm`: the low-inertia backdrivable 3-DOF arm, hammering by Monte Carlo control
(SPEC section 4). The arm is bolted to a table: it has no push sweep."""
from mjxbal.robots import RobotInfo
from mjxbal.robots.arm.settings import ArmStudySettings

ROBOT = RobotInfo(
    name="arm", summary="backdrivable 3-DOF arm, hammering (Monte Carlo control)",
    study_settings=ArmStudySettings, has_bench=True,
    no_sweep="robot 'arm' is bolted to a table and has no push sweep; its experiments: "
             "python -m mjxbal.experiments arm")
