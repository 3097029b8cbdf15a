"""`slider`: the smallest robot, written the way CONTRIBUTING.md says, to check that the
house takes a new robot without touching a command line. A 1 kg block on a rail with
viscous damping c, pushed along the rail; it fails when it slides farther than d. The
momentum balance m dv = F dt - c v dt integrates to a displacement of J / c for an
impulse J, so the largest impulse survived is c d (with a brake of gain k: (c + k) d),
a known answer for the generic sweep and for a study under two readings. Register it
with `mjxbal.registry.register(toyrobot.ENTRY)`."""
from mjxbal.registry import Robot
from mjxbal.robots import RobotInfo
from toyrobot.settings import SliderStudySettings, SliderSweepSettings

ROBOT = RobotInfo(name="slider", summary="a damped block on a rail (test robot)",
                  sweep_settings=SliderSweepSettings, study_settings=SliderStudySettings)
ENTRY = Robot("slider", {"slider": "toyrobot.env:SliderEnv"}, "toyrobot")
