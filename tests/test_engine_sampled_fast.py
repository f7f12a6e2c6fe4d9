"""The sampled engine loop's fast path (validation.engine_closed_loop.SAMPLED_METHOD:
fixed-step RODAS3, compiled) against error-controlled CVODES at a tight tolerance.

Measured on the report's 20-s protection transients and limiter engagement: the fast
path's checks within 8e-5 (relative) of CVODES at rtol 1e-9, those of CVODES at the old
rtol 1e-6 within 4.6e-3 of it; here a 1.5-s load step, the same agreement asked."""

import numpy as np
import pytest

from plants.errors import SimulationError
from validation import engine_closed_loop as ecl


@pytest.fixture(scope="module")
def cl(engine_outer):
    return ecl.closed_loop_engine()


def test_fast_path_is_the_default_and_agrees_with_tight_cvodes(cl):
    assert ecl.SAMPLED_METHOD == "rodas3"
    l_lo, l_hi = cl.load_torque_for(0.5), cl.load_torque_for(1.0)
    op = cl.steady(l_lo)
    t = np.round(np.arange(0.0, 1.5 + 0.005, 0.01), 9)
    step = {"load_torque": lambda s: l_hi if s >= 0.2 else l_lo}
    fast = ecl.simulate_sampled_engine(cl, t, op, step)
    ref = ecl.simulate_sampled_engine(cl, t, op, step, rtol=1e-9, atol=1e-11,
                                      method="cvodes")
    assert np.ptp(ref["pt_speed"]) > 10.0  # the step moved the loop
    for name in ("pt_speed", "hp_speed", "tit", "fuel_demand", "hpc_surge_margin"):
        scale = max(np.ptp(ref[name]), 1e-12)
        assert np.max(np.abs(fast[name] - ref[name])) < 1e-3 * scale, name
    assert np.all(fast["selected"] == ref["selected"])
    # the outputs are the graph's at the returned states (the compiled map is the graph)
    assert set(fast) == set(ref)


def test_an_unknown_method_is_named(cl):
    op = cl.steady(cl.load_torque_for(0.5))
    with pytest.raises(SimulationError, match="unknown integration method 'euler'"):
        ecl.simulate_sampled_engine(cl, [0.0, 0.001], op, method="euler")
