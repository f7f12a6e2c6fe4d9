"""Model sets on the shared executor: the same models for any number of workers, the
same as the one-chain continuation to solver tolerance, failures named with their point."""
import numpy as np
import pytest

from linearize import model_set
from linearize.errors import TrimError
from linearize.model_set import CHUNK_POINTS
from plants.errors import ArgumentTypeError
from plants.registry import load

GRID = {"supply_pressure": [15e5, 37e5],
        "piston_position": list(np.linspace(0.008, 0.052, 12))}  # 24 points: 2 chunks


@pytest.fixture(scope="module")
def igv():
    return load("igv")


@pytest.fixture(scope="module")
def sets(igv):
    opts = dict(free=["current"], inputs=["current"])
    return (model_set(igv, GRID, **opts), model_set(igv, GRID, jobs=1, **opts),
            model_set(igv, GRID, jobs=2, **opts))


def test_grid_spans_more_than_one_chunk():
    assert len(GRID["supply_pressure"]) * len(GRID["piston_position"]) > CHUNK_POINTS


def test_models_identical_for_one_and_two_workers(sets):
    _, one, two = sets
    assert one.points == two.points
    for a, b in zip(one.models, two.models):
        for m in "ABCD":
            assert np.array_equal(getattr(a, m), getattr(b, m))
    assert [op.input("current") for op in one.operating_points] == \
        [op.input("current") for op in two.operating_points]


def test_chunked_matches_one_chain(sets):
    chain, one, _ = sets
    for a, b in zip(chain.models, one.models):
        scale = np.max(np.abs(a.A))
        assert np.max(np.abs(a.A - b.A)) <= 1e-9 * scale
    currents = np.array([op.input("current") for op in chain.operating_points])
    assert np.allclose(currents, [op.input("current") for op in one.operating_points],
                       rtol=1e-9, atol=1e-12)


def test_progress_reaches_the_total(igv):
    seen = []
    model_set(igv, GRID, free=["current"], jobs=1,
              progress=lambda done, total, point: seen.append((done, total)))
    assert seen[-1] == (24, 24) and [d for d, _ in seen] == sorted(d for d, _ in seen)


def test_failed_point_is_named_from_a_worker(igv):
    # a stroke beyond the travel cannot be trimmed: the error names that point
    grid = {"piston_position": [0.01] * 17 + [5.0]}
    with pytest.raises(TrimError, match="piston_position=5"):
        model_set(igv, grid, free=["current"], jobs=2)


@pytest.mark.parametrize("jobs", [0, -1, 1.5, True, "2", 10**6])
def test_bad_jobs_refused(igv, jobs):
    with pytest.raises(ArgumentTypeError, match="jobs"):
        model_set(igv, {"piston_position": [0.03]}, free=["current"], jobs=jobs)
