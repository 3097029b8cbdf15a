"""The execution scores on hand-made traces: first pole contact, recoveries (a contact
followed by a return within the upright band) and an oscillation that grows."""
import numpy as np

from mjxbal.robots.nao import execution as ex

DT = 0.05


def test_first_contact_and_no_contact():
    pole = np.zeros(100, bool)
    assert ex.first_contact_s(pole, DT) == float("inf")
    pole[40:45] = True
    assert ex.first_contact_s(pole, DT) == 41 * DT


def test_a_recovery_needs_the_upright_band_before_the_next_contact():
    pitch = np.full(100, 0.3)
    pole = np.zeros(100, bool)
    pole[10:15] = True          # contact, then back through upright
    pitch[20:25] = 0.0
    pole[40:45] = True          # contact, stays leaning: no recovery
    pole[60:65] = True          # contact, upright again at the end
    pitch[90:] = -0.01
    assert ex.recoveries(pitch, pole) == 2
    assert ex.recoveries(pitch, np.zeros(100, bool)) == 0


def test_growth_is_read_from_the_half_swings_before_the_first_contact():
    t = np.arange(400) * DT
    growing = 0.01 * np.exp(0.15 * t) * np.sin(2 * np.pi * t / 2.0)
    steady = 0.05 * np.sin(2 * np.pi * t / 2.0)
    none = np.zeros(400, bool)
    assert ex.grows(growing, none, DT)
    assert not ex.grows(steady, none, DT)
    early = none.copy()
    early[int(3.0 / DT)] = True  # a contact before 5 s: not Fig. 5's slow growth
    assert not ex.grows(growing, early, DT)
    assert not ex.grows(np.linspace(0.0, 0.3, 400), none, DT)  # no swing at all
