"""The sole the env uses is the one the paper's constraints pick (`soles.choose_sole`,
recomputed from passive falls on native MuJoCo), and the stand's poles catch a fall."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjxbal import envs
from mjxbal.envs.nao import sole as nao_sole
from mjxbal.loops.rollout import Policy
from mjxbal.robots.nao import execution, soles

pytestmark = pytest.mark.timeout(600)


@pytest.fixture(scope="module")
def falls():
    return [soles.passive_fall(n, s) for n, s in soles.candidates().items()]


def test_the_default_sole_is_the_rules_choice(falls):
    chosen = soles.choose_sole(falls)
    assert chosen.shape == nao_sole.CHOSEN == envs.make("nao").config.sole
    assert chosen.forward_sign == 1 and chosen.backward_sign == -1
    assert chosen.backward_s < chosen.forward_s  # backward is the easier way


def test_the_one_sided_sole_cannot_lose_upright_forward(falls):
    """The last landing's sole: nudged forward it rocks back and falls backward."""
    one = next(f for f in falls if f.shape == nao_sole.ONE_SIDED)
    assert one.forward_sign == -1 and not one.meets
    assert one.front_radius > one.com_height > one.back_radius


def test_a_symmetric_sole_falls_the_same_both_ways(falls):
    sym = next(f for f in falls if f.name.startswith("symmetric"))
    assert sym.forward_sign == 1 and sym.backward_sign == -1
    assert sym.forward_s == pytest.approx(sym.backward_s, abs=0.05)


def test_the_poles_catch_the_head_before_the_fall_angle():
    """Arms still on the stand for 8 s: the head reaches a pole, the torso stops there
    (well short of lying down) and no fall angle ends the execution."""
    env = envs.make("nao", control_dt=0.0516, actions="shoulder_angle",
                    **execution.execution_env_config())
    still = Policy(act=lambda m, o, k: (jnp.float32(1.5708), m))
    run = jax.jit(lambda k: execution.execute(env, still, k, 155))
    ex = run(jax.random.PRNGKey(1))
    pole, pitch = np.asarray(ex.pole), np.asarray(ex.pitch)
    assert pole.any()
    first = int(np.argmax(pole))
    assert np.abs(pitch[first:]).max() < 0.45
    assert np.isfinite(pitch).all()


def test_each_sole_reading_trains_on_the_sole_it_names():
    """The study's sole readings (`--parts soles`) build their training env on their own
    sole and the paper's readings on the chosen one: the glue the end-to-end run
    (tests/test_nao_sweep.py, the paper's readings only) leaves out."""
    from mjxbal.robots.nao import study
    from mjxbal.robots.nao.settings import NaoStudySettings
    from mjxbal.runner import readings
    shapes = soles.candidates()
    chosen = next(iter(shapes))
    s = NaoStudySettings(parts=("paper", "soles"))
    got = {r.name: study._env_for(readings.settings_for(s, r), shapes, chosen).config.sole
           for r in study.study_readings(s)}
    for r in study.SOLE_READINGS:
        assert got.pop(r.name) == shapes[r.name] != shapes[chosen]
    assert got and all(sole == shapes[chosen] for sole in got.values())
