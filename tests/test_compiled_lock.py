"""plants.compiled: two builders of the same library (two report workers on a cold
cache) compile it once; the second waits for the first and loads its result."""

import threading
import time

import casadi as ca
import numpy as np
import pytest

from plants import compiled as compiled_module
from plants.compiled import compiled_graph, compiler_available

needs_compiler = pytest.mark.skipif(not compiler_available(), reason="no C compiler")


@needs_compiler
def test_concurrent_builders_compile_once(tmp_path, monkeypatch):
    monkeypatch.setenv("TURBOCTL_CACHE", str(tmp_path))
    real, builds = compiled_module._build, []

    def slow_build(*args, **kwargs):
        builds.append(threading.get_ident())
        time.sleep(0.5)  # the other builder arrives while this one compiles
        return real(*args, **kwargs)

    monkeypatch.setattr(compiled_module, "_build", slow_build)
    x = ca.SX.sym("x", 2)
    fun = ca.Function("lock_probe", [x], [ca.sin(x) * x[0]])
    got = []
    threads = [threading.Thread(target=lambda: got.append(compiled_graph(fun)))
               for _ in range(2)]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert len(builds) == 1
    assert [f.class_name() for f in got] == ["External", "External"]
    v = np.array([0.4, -0.7])
    for f in got:
        np.testing.assert_allclose(np.asarray(f(v)).ravel(), np.asarray(fun(v)).ravel(),
                                   rtol=1e-14)
