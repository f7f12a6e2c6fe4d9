"""The disk-based gain margin is python-control's (already in dB: not 20 log10 of it
again), and agrees with the disk margin alpha through the balanced disk's real-axis
intercept gamma_max = (1 + alpha/2) / (1 - alpha/2) (Seiler, Packard and Gahinet, 'An
introduction to disk margins', IEEE Control Systems 2020); the reference is that formula,
not the implementation."""
import math

from design.analysis import loop_metrics
from design.controllers import Controller
from design.ecu import Lvdt
from design.loops import FeedbackLoop
from design.synthetic import ehsa_like, fcu_like


def _loops():
    ehsa = FeedbackLoop("ehsa", ehsa_like(), actuator="current", output="piston_position",
                        disturbance="load_force", sensor=Lvdt(gain=100.0), bias=0.3)
    fcu = FeedbackLoop("fcu", fcu_like(), actuator="current",
                       output="metering_valve_position", sensor=Lvdt(gain=4000.0), bias=0.4)
    return [ehsa.with_controller(Controller("pi", {"kp": 0.5, "ki": 2.0}, sign=-1)),
            fcu.with_controller(Controller("pi", {"kp": 2e-4, "ki": 4e-3}, sign=-1))]


def test_disk_gain_margin_in_db_from_alpha():
    for loop in _loops():
        for discrete in (True, False):
            m = loop_metrics(loop, discrete)
            alpha = m["disk_margin"]
            if alpha >= 2:  # the disk covers every gain increase
                assert m["disk_gain_margin_db"] == math.inf
                continue
            expected = 20 * math.log10((1 + alpha / 2) / (1 - alpha / 2))
            assert math.isclose(m["disk_gain_margin_db"], expected, rel_tol=1e-9), \
                (loop.name, discrete, m["disk_gain_margin_db"], expected)
            # the disk margin is the more conservative one
            assert m["disk_gain_margin_db"] <= m["gain_margin_db"] + 1e-9
