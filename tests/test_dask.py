"""Point-wise queries on dask arrays: the same answers as NumPy, lazily.

One dask.distributed LocalCluster (two worker processes on loopback) serves
the whole module, so payloads really cross process boundaries.
"""

from __future__ import annotations

import pickle
import subprocess
import sys

import numpy as np
import pytest

da = pytest.importorskip("dask.array")
distributed = pytest.importorskip("distributed")

from geoml_math import _dask  # noqa: E402
from geoml_math.geometry import (  # noqa: E402
    inside_solid,
    sheet_elevation,
    sheet_interpolator,
)
from tests._meshes import box, grid_sheet, icosphere, read_only  # noqa: E402


@pytest.fixture(scope="module")
def client():
    cluster = distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
    )
    c = distributed.Client(cluster)
    yield c
    c.close()
    cluster.close()


@pytest.fixture(scope="module")
def sphere():
    return icosphere(3)


@pytest.fixture(scope="module")
def queries():
    return np.random.default_rng(7).uniform(-1.3, 1.3, (6000, 3))


def payload_keys(x):
    graph = dict(x.__dask_graph__())
    return [k for k in graph if str(k).startswith(_dask.PAYLOAD_PREFIX)]


def tasks_at_least(x, nbytes):
    """Keys whose task pickles to at least nbytes."""
    graph = dict(x.__dask_graph__())
    return [k for k, v in graph.items() if len(pickle.dumps(v)) >= nbytes]


# ----------------------------------------------------------------- detection
def test_importing_geometry_does_not_import_dask():
    code = (
        "import sys, numpy as np; import geoml_math.geometry as g; "
        "g.inside_solid(([[0,0,0],[1,0,0],[0,1,0],[0,0,1]], "
        "[[0,2,1],[0,1,3],[0,3,2],[1,2,3]]), [[0.1,0.1,0.1]]); "
        "print('dask' in sys.modules)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize(
    "x, expected",
    [
        (np.zeros((3, 3)), False),
        ([[0.0, 0.0, 0.0]], False),
        (da.zeros((3, 3), chunks=2), True),
    ],
)
def test_is_dask_array_tells_dask_arrays_from_others(x, expected):
    assert _dask.is_dask_array(x) is expected


# -------------------------------------------------------------- inside_solid
@pytest.mark.parametrize("method", ["embree", "fast_winding_number"])
def test_inside_solid_on_dask_gives_the_numpy_answer(client, sphere, queries, method):
    lazy = inside_solid(sphere, da.from_array(queries, chunks=(700, 3)), method=method)
    assert _dask.is_dask_array(lazy)
    assert lazy.dtype == bool and lazy.shape == (len(queries),)
    got = client.compute(lazy).result()
    expected = inside_solid(sphere, queries, method=method)
    assert isinstance(got, np.ndarray)
    np.testing.assert_array_equal(got, expected)
    assert 0 < expected.sum() < len(queries)


def test_inside_solid_on_dask_leaves_the_numpy_path_as_it_was(sphere, queries):
    got = inside_solid(sphere, queries)
    assert type(got) is np.ndarray and got.dtype == bool


def test_chunk_boundaries_on_mesh_vertices_change_nothing(client):
    pts, tri = box()
    # mesh vertices, edge midpoints and the centre, cut so that every block
    # boundary falls on a row that is a mesh vertex
    mids = (pts[tri[:, 0]] + pts[tri[:, 1]]) / 2.0
    q = np.vstack([pts, mids, [[0.5, 0.5, 0.5]], pts[::-1], mids + 1e-9])
    expected = inside_solid((pts, tri), q)
    for chunks in [(8, len(q) - 8), (1,) * len(q), (3, 5, 8, len(q) - 16)]:
        lazy = inside_solid((pts, tri), da.from_array(q, chunks=(chunks, 3)))
        np.testing.assert_array_equal(client.compute(lazy).result(), expected)


def test_inside_solid_graph_holds_the_mesh_once(sphere, queries):
    pts, tri = sphere
    mesh_bytes = pts.nbytes + tri.nbytes
    few = inside_solid(sphere, da.from_array(queries, chunks=(3000, 3)))
    many = inside_solid(sphere, da.from_array(queries, chunks=(200, 3)))
    assert many.npartitions == 30
    assert len(payload_keys(many)) == 1
    # from_array's blocks are small; the one task as large as the mesh is it
    assert tasks_at_least(many, mesh_bytes) == payload_keys(many)
    grow = len(pickle.dumps(dict(many.__dask_graph__()))) - len(
        pickle.dumps(dict(few.__dask_graph__()))
    )
    # 28 more blocks; had each carried the mesh it would be 28 meshes more
    assert grow < mesh_bytes


def test_inside_solid_on_dask_joins_column_chunks(client, sphere, queries):
    lazy = inside_solid(sphere, da.from_array(queries, chunks=(1000, 1)))
    np.testing.assert_array_equal(
        client.compute(lazy).result(), inside_solid(sphere, queries)
    )


def test_inside_solid_on_dask_does_not_write_into_the_mesh(client, sphere, queries):
    pts, tri = read_only(*sphere)
    lazy = inside_solid((pts, tri), da.from_array(queries, chunks=(2000, 3)))
    np.testing.assert_array_equal(
        client.compute(lazy).result(), inside_solid(sphere, queries)
    )


@pytest.mark.parametrize(
    "coords, error, match",
    [
        (da.zeros((10, 2), chunks=5), ValueError, r"\(n, 3\).*shape \(10, 2\)"),
        (da.zeros(10, chunks=5), ValueError, r"shape \(10,\)"),
        (da.zeros((10, 3), chunks=5, dtype=complex), TypeError, "real numbers"),
    ],
)
def test_inside_solid_on_dask_refuses_bad_coordinates_at_once(
    sphere, coords, error, match
):
    with pytest.raises(error, match=match):
        inside_solid(sphere, coords)


def test_inside_solid_on_dask_refuses_an_unknown_method_at_once(sphere):
    with pytest.raises(ValueError, match="method"):
        inside_solid(sphere, da.zeros((4, 3), chunks=2), method="guess")


def test_inside_solid_on_dask_checks_the_body_once_at_the_door():
    pts, tri = box()
    with pytest.raises(ValueError, match="not a closed manifold"):
        inside_solid((pts, tri[1:]), da.zeros((4, 3), chunks=2), check=True)


def test_nan_in_a_block_is_raised_when_computed(sphere):
    q = np.zeros((6, 3))
    q[4, 1] = np.nan
    lazy = inside_solid(sphere, da.from_array(q, chunks=(3, 3)))
    with pytest.raises(ValueError, match="NaN|finite"):
        lazy.compute(scheduler="sync")


# ----------------------------------------------------------- sheet_elevation
def test_sheet_elevation_on_dask_gives_the_numpy_answer(client):
    pts, tri = grid_sheet(7, 6, z=lambda x, y: 0.3 * x - 0.2 * y * y)
    pts = pts + np.array([6e6, 7e6, 0.0])
    f = sheet_interpolator(pts, tri)
    q = np.random.default_rng(3).uniform(-0.5, 6.5, (3000, 3)) + [6e6, 7e6, 0]
    lazy = _dask.map_sheet_elevation(f, da.from_array(q, chunks=(400, 3)))
    got = client.compute(lazy).result()
    expected = sheet_elevation(f, q)
    np.testing.assert_array_equal(got, expected)
    assert np.isnan(expected).any() and np.isfinite(expected).any()


def test_sheet_payload_rebuilds_the_interpolator_after_pickling():
    f = sheet_interpolator(*grid_sheet(4, 4, z=lambda x, y: x + y))
    q = np.array([[0.5, 0.5], [2.5, 1.0], [9.0, 9.0]])
    clone = pickle.loads(pickle.dumps(_dask._Sheet(f)))
    np.testing.assert_array_equal(
        sheet_elevation(clone.interpolator, q), sheet_elevation(f, q)
    )


def test_sheet_elevation_on_dask_refuses_a_non_interpolator():
    with pytest.raises(TypeError, match="LinearTriInterpolator"):
        _dask.map_sheet_elevation(object(), da.zeros((4, 2), chunks=2))
