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

from geoml_math import _blockwise  # noqa: E402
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
    return [k for k in graph if str(k).startswith(_blockwise.PAYLOAD_PREFIX)]


def pickled_sizes(x):
    """Pickled size of the payload task and of each block task of x."""
    graph = dict(x.__dask_graph__())
    (key,) = payload_keys(x)
    blocks = [len(pickle.dumps(v)) for k, v in graph.items() if k[0] == x.name]
    return len(pickle.dumps(graph[key])), blocks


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
    assert _blockwise.is_dask_array(x) is expected


# -------------------------------------------------------------- inside_solid
@pytest.mark.parametrize("method", ["embree", "fast_winding_number"])
def test_inside_solid_on_dask_gives_the_numpy_answer(client, sphere, queries, method):
    lazy = inside_solid(sphere, da.from_array(queries, chunks=(700, 3)), method=method)
    assert _blockwise.is_dask_array(lazy)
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
    payload, blocks = pickled_sizes(many)
    assert payload > mesh_bytes and len(blocks) == 30
    assert max(blocks) < mesh_bytes / 20
    grow = len(pickle.dumps(dict(many.__dask_graph__()))) - len(
        pickle.dumps(dict(few.__dask_graph__()))
    )
    # 28 more blocks; had each carried the mesh it would be 28 meshes more
    assert grow < mesh_bytes


def test_inside_solid_on_dask_builds_the_engine_once_per_process(
    monkeypatch, sphere, queries
):
    from geoml_math.geometry import _inside

    built = []
    engine = _inside._engine

    def counting(*args):
        built.append(args[0])
        return engine(*args)

    monkeypatch.setattr(_inside, "_engine", counting)
    lazy = inside_solid(sphere, da.from_array(queries, chunks=(1000, 3)))
    got = lazy.compute(scheduler="sync")
    assert built == ["embree"] and lazy.npartitions == 6
    np.testing.assert_array_equal(got, inside_solid(sphere, queries))


def test_inside_solid_payload_travels_without_its_engine(sphere, queries):
    from geoml_math.geometry._inside import _Body

    body = _Body(*sphere, "auto", 1000)
    np.testing.assert_array_equal(body.inside(queries), inside_solid(sphere, queries))
    assert body._built is not None
    clone = pickle.loads(pickle.dumps(body))
    assert clone._built is None
    np.testing.assert_array_equal(clone.inside(queries), body.inside(queries))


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


def nan_at_row_500(columns=3, offset=0.0):
    q = np.random.default_rng(11).uniform(-0.9, 0.9, (1000, columns)) + offset
    q[500, 1] = np.nan
    return q


def numpy_and_dask_messages(numpy_call, dask_call, q, chunks=137, compute=None):
    """str() of the ValueError from the NumPy path and from the computed dask one."""
    with pytest.raises(ValueError) as numpy_error:
        numpy_call(q)
    lazy = dask_call(da.from_array(q, chunks=(chunks, q.shape[1])))
    with pytest.raises(ValueError) as dask_error:
        if compute is None:
            da.compute(lazy, scheduler="sync")
        else:
            compute(lazy)
    return str(numpy_error.value), str(dask_error.value)


def test_nan_in_a_block_names_the_row_and_shape_of_the_array(sphere):
    q = nan_at_row_500()
    want, got = numpy_and_dask_messages(
        lambda x: inside_solid(sphere, x), lambda x: inside_solid(sphere, x), q
    )
    assert "row 500 is [" in want and "(shape (1000, 3))" in want
    assert got == want


def test_nan_in_a_block_names_the_array_row_on_the_cluster(client, sphere):
    q = nan_at_row_500()
    want, got = numpy_and_dask_messages(
        lambda x: inside_solid(sphere, x),
        lambda x: inside_solid(sphere, x, method="fast_winding_number"),
        q,
        compute=lambda lazy: client.compute(lazy).result(),
    )
    assert got == want


def test_nan_in_a_block_of_unknown_place_says_the_row_is_the_blocks(sphere):
    q = np.zeros((10, 3))
    q[8, 0] = np.nan
    lazy_q = da.from_array(q, chunks=(4, 3))
    lazy_q = lazy_q[da.from_array(np.arange(10) % 2 == 0, chunks=4)]  # rows unknown
    with pytest.raises(ValueError, match=r"row 0 is \[nan.*chunk sizes are unknown"):
        inside_solid(sphere, lazy_q).compute(scheduler="sync")


def test_coordinates_of_the_wrong_shape_get_the_numpy_message_at_once(sphere):
    with pytest.raises(ValueError) as numpy_error:
        inside_solid(sphere, np.zeros((10, 2)))
    with pytest.raises(ValueError) as dask_error:
        inside_solid(sphere, da.zeros((10, 2), chunks=5))
    assert str(dask_error.value) == str(numpy_error.value)


# ----------------------------------------------------------- sheet_elevation
@pytest.mark.parametrize("columns", [2, 3])
def test_sheet_elevation_nan_in_a_block_names_the_array_row(columns):
    f = sheet_interpolator(*grid_sheet(4, 4, z=lambda x, y: x + y))
    q = nan_at_row_500(columns, offset=1.5)
    want, got = numpy_and_dask_messages(
        lambda x: sheet_elevation(f, x), lambda x: sheet_elevation(f, x), q
    )
    assert "row 500 is [" in want and f"(shape (1000, {columns}))" in want
    assert got == want


def test_sheet_elevation_on_dask_gives_the_numpy_answer(client):
    pts, tri = grid_sheet(7, 6, z=lambda x, y: 0.3 * x - 0.2 * y * y)
    pts = pts + np.array([6e6, 7e6, 0.0])
    f = sheet_interpolator(pts, tri)
    q = np.random.default_rng(3).uniform(-0.5, 6.5, (3000, 3)) + [6e6, 7e6, 0]
    lazy = sheet_elevation(f, da.from_array(q, chunks=(400, 3)))
    got = client.compute(lazy).result()
    expected = sheet_elevation(f, q)
    np.testing.assert_array_equal(got, expected)
    assert np.isnan(expected).any() and np.isfinite(expected).any()


def test_sheet_payload_rebuilds_the_interpolator_after_pickling():
    from geoml_math.geometry import _sheet

    f = sheet_interpolator(*grid_sheet(4, 4, z=lambda x, y: x + y))
    q = np.array([[0.5, 0.5], [2.5, 1.0], [9.0, 9.0]])
    clone = pickle.loads(pickle.dumps(getattr(f, _sheet._RECIPE)))
    np.testing.assert_array_equal(_sheet._sheet_block(clone, q), sheet_elevation(f, q))


def test_sheet_elevation_on_dask_refuses_a_non_interpolator():
    with pytest.raises(TypeError, match="LinearTriInterpolator"):
        sheet_elevation(object(), da.zeros((4, 2), chunks=2))


# ---------------------------------------------------------------- HermiteRBF
@pytest.fixture(scope="module")
def rbf():
    from geoml_math.rbf import HermiteRBF

    pts, _ = icosphere(1)
    return HermiteRBF(pts * [1.0, 0.8, 0.6] + [6e6, 7e6, 100.0], normals=pts)


@pytest.fixture(scope="module")
def rbf_queries():
    rng = np.random.default_rng(5)
    return rng.uniform(-1.2, 1.2, (2500, 3)) + [6e6, 7e6, 100.0]


def rbf_requests(rbf, x, chunks=(600, 3)):
    lazy_x = da.from_array(x, chunks=chunks)
    value = rbf(lazy_x)
    gradient = rbf.gradient(lazy_x)
    both = rbf.evaluate(lazy_x)
    v, g = rbf.evaluate(x)
    return [value, gradient, *both], [rbf(x), g, v, g]


def test_hermite_rbf_on_dask_gives_the_numpy_answers(rbf, rbf_queries):
    lazy, expected = rbf_requests(rbf, rbf_queries)
    assert lazy[0].shape == (2500,) and lazy[1].shape == (2500, 3)
    for out, want in zip(da.compute(*lazy, scheduler="sync"), expected):
        np.testing.assert_array_equal(out, want)


@pytest.mark.slow  # each worker imports TensorFlow
def test_tensorflow_paths_on_the_cluster_agree_with_numpy(client, rbf, rbf_queries):
    # TensorFlow's reductions depend on its thread count, which differs in
    # a dask worker (one thread) from this process: rounding apart, not more
    from geoml_math.interpolate import CubicConv3DSeparable

    lazy, expected = rbf_requests(rbf, rbf_queries)
    interp, values, q = cubic_case(2)
    lazy.append(interp.interpolate(values, da.from_array(q, chunks=400)))
    expected.append(interp.interpolate(values, q).numpy())
    assert isinstance(interp, CubicConv3DSeparable)
    for out, want in zip(client.gather(client.compute(lazy)), expected):
        np.testing.assert_allclose(out, want, rtol=4e-16, atol=1e-13)


def test_hermite_rbf_graph_holds_the_model_once(rbf, rbf_queries):
    lazy = rbf(da.from_array(rbf_queries, chunks=(100, 3)))
    assert lazy.npartitions == 25
    assert len(payload_keys(lazy)) == 1
    model_bytes = rbf._alpha.nbytes + rbf._centres.nbytes + rbf._beta.nbytes
    payload, blocks = pickled_sizes(lazy)
    assert payload > model_bytes and len(blocks) == 25
    assert max(blocks) < model_bytes / 4


def test_hermite_rbf_on_dask_refuses_the_wrong_dimension(rbf):
    with pytest.raises(ValueError, match=r"x must be a \(n, 3\)"):
        rbf(da.zeros((4, 2), chunks=2))


@pytest.mark.parametrize("what", ["value", "gradient", "evaluate"])
def test_hermite_rbf_nan_in_a_block_names_the_array_row(rbf, what):
    q = nan_at_row_500(offset=np.array([6e6, 7e6, 100.0]))
    call = {
        "value": lambda x: rbf(x),
        "gradient": lambda x: rbf.gradient(x),
        "evaluate": lambda x: rbf.evaluate(x),
    }[what]
    want, got = numpy_and_dask_messages(call, call, q)
    assert want.startswith("x must be finite, but row 500 is [")
    assert want.endswith("(shape (1000, 3))")
    assert got == want


# --------------------------------------------------------- cubic convolution
def cubic_case(columns):
    from geoml_math.interpolate import CubicConv3DSeparable

    axes = [np.linspace(0, 4, 9), np.linspace(-1, 1, 7), np.linspace(10, 13, 5)]
    interp = CubicConv3DSeparable(axes)
    x, y, z = np.meshgrid(*axes, indexing="ij")
    values = (np.sin(x) * y + z**2).ravel(order="F")
    if columns:
        values = np.column_stack([values, -2.0 * values])
    q = np.random.default_rng(2).uniform([0, -1, 10], [4, 1, 13], (1500, 3))
    return interp, values, q


@pytest.mark.parametrize("columns", [None, 2])
def test_cubic_convolution_on_dask_gives_the_numpy_answer(columns):
    interp, values, q = cubic_case(columns)
    lazy = interp.interpolate(values, da.from_array(q, chunks=(400, 3)))
    got = lazy.compute(scheduler="sync")
    np.testing.assert_array_equal(got, interp.interpolate(values, q).numpy())
    assert got.shape == ((1500,) if columns is None else (1500, columns))


def test_cubic_convolution_on_dask_raises_outside_the_grid_when_computed():
    from geoml_math.interpolate import CubicConv1D

    interp = CubicConv1D([np.linspace(0, 1, 5)])
    lazy = interp.interpolate(
        np.arange(5.0), da.from_array(np.array([0.5, 2.0]), chunks=1)
    )
    with pytest.raises(ValueError, match="outside the grid"):
        lazy.compute(scheduler="sync")


def outside_at_rows_500_and_510():
    interp, values, q = cubic_case(None)
    q = q[:1000].copy()
    q[500, 0] = 4.5  # past the grid's end, 4
    q[510, 2] = 9.0  # before its start, 10
    return interp, values, q


def test_cubic_convolution_outside_the_grid_names_the_array_rows():
    interp, values, q = outside_at_rows_500_and_510()
    want, got = numpy_and_dask_messages(
        lambda x: interp.interpolate(values, x),
        lambda x: interp.interpolate(values, x),
        q,
    )
    assert want.startswith("coordinates: 2 of 1000 queries lie outside the grid ")
    assert "(first: row 500, axis 0, value " in want
    # rows 411 to 547 are the fourth block of 137; the others were not counted
    assert got == f"{want} [counted in rows 411 to 547 only, the block that raised]"


def test_cubic_convolution_outside_the_grid_in_one_block_is_the_numpy_message():
    interp, values, q = outside_at_rows_500_and_510()
    want, got = numpy_and_dask_messages(
        lambda x: interp.interpolate(values, x),
        lambda x: interp.interpolate(values, x),
        q,
        chunks=1000,
    )
    assert got == want


def test_cubic_convolution_nan_in_a_block_is_the_numpy_message():
    interp, values, q = outside_at_rows_500_and_510()
    q[[500, 510]] = [2.0, 0.0, 11.0]
    q[700, 1] = np.nan
    want, got = numpy_and_dask_messages(
        lambda x: interp.interpolate(values, x),
        lambda x: interp.interpolate(values, x),
        q,
    )
    assert got == want


def test_cubic_convolution_on_dask_checks_values_at_once():
    from geoml_math.interpolate import CubicConv1D

    interp = CubicConv1D([np.linspace(0, 1, 5)])
    with pytest.raises(ValueError, match="values must be"):
        interp.interpolate(np.arange(4.0), da.zeros((3, 1), chunks=1))


# ------------------------------------------------------ declustering_weights
@pytest.fixture(scope="module")
def samples():
    rng = np.random.default_rng(1)
    xyz = np.vstack([rng.uniform(0, 10, (2000, 3)), rng.normal(5, 0.3, (1500, 3))])
    values = np.sin(xyz[:, 0]) + (np.arange(len(xyz)) >= 2000)
    return xyz + [6e6, 7e6, 0.0], values


# 1.0: 12**3 cells, counted dense; 0.05: 201**3 cells, counted sparse
@pytest.mark.parametrize("cell", [1.0, 0.05, 3.3])
def test_declustering_on_dask_with_a_cell_gives_the_numpy_weights(
    client, samples, cell
):
    from geoml_math.geometry import declustering_weights

    xyz, _ = samples
    lazy, got_cell = declustering_weights(
        da.from_array(xyz, chunks=(600, 3)), cell=cell
    )
    assert _blockwise.is_dask_array(lazy) and got_cell == cell
    got = client.compute(lazy).result()
    expected, _ = declustering_weights(xyz, cell=cell)
    # the counts are exact; only the final scale to sum n may round apart
    np.testing.assert_allclose(got, expected, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(got / got[0], expected / expected[0])
    assert got.sum() == pytest.approx(len(xyz), rel=1e-12)


@pytest.mark.parametrize("origins, n_sizes", [(4, 24), (2, 7)])
def test_declustering_on_dask_chooses_the_numpy_cell(client, samples, origins, n_sizes):
    from geoml_math.geometry import declustering_weights

    xyz, values = samples
    values = values.copy()
    values[::97] = np.nan  # ignored for the choice, weighted all the same
    lazy, cell = declustering_weights(
        da.from_array(xyz, chunks=(900, 3)),
        da.from_array(values, chunks=500),
        origins=origins,
        n_sizes=n_sizes,
    )
    expected, expected_cell = declustering_weights(
        xyz, values, origins=origins, n_sizes=n_sizes
    )
    assert type(cell) is float and cell == expected_cell
    np.testing.assert_allclose(client.compute(lazy).result(), expected, rtol=1e-14)


def test_declustering_on_dask_in_one_place_gives_unit_weights():
    from geoml_math.geometry import declustering_weights

    lazy, cell = declustering_weights(da.ones((5, 2), chunks=2), cell=2.0)
    np.testing.assert_array_equal(lazy.compute(scheduler="sync"), np.ones(5))
    assert cell == 2.0


def test_declustering_on_dask_needs_a_cell_or_values():
    from geoml_math.geometry import declustering_weights

    with pytest.raises(ValueError, match="needs a cell, or values"):
        declustering_weights(da.zeros((5, 2), chunks=2))


def test_declustering_on_dask_refuses_misaligned_values():
    from geoml_math.geometry import declustering_weights

    with pytest.raises(ValueError, match=r"values must be a \(5,\) array"):
        declustering_weights(da.zeros((5, 2), chunks=2), np.zeros(4))


# ------------------------------------------------------------ chunked contour
def rbf_grid(n=27):
    return [np.linspace(-1.3, 1.3, n) + o for o in (6e6, 7e6, 100.0)]


@pytest.mark.parametrize("chunk", [5, (4, 7, 9), 1000])
def test_contour_in_chunks_equals_contour_in_one_piece(rbf, chunk):
    from geoml_math.geometry import open_edges
    from geoml_math.rbf._chunked import chunked_contour
    from geoml_math.testing import assert_same_surface

    whole = rbf.contour(rbf_grid(), name="ore")
    pieces = rbf.contour(rbf_grid(), name="ore", chunk=chunk)
    direct = chunked_contour(rbf, rbf_grid(), chunk=chunk, name="ore")
    assert_same_surface(whole.points, whole.triangles, pieces.points, pieces.triangles)
    np.testing.assert_array_equal(pieces.triangles, direct.triangles)
    assert pieces.closed and open_edges(pieces.points, pieces.triangles) == 0
    assert pieces.name == "ore" and len(pieces.normals) == len(pieces.points)
    np.testing.assert_allclose(np.linalg.norm(pieces.normals, axis=1), 1.0)


def test_contour_of_a_grid_too_large_for_one_piece_runs_in_blocks(rbf, monkeypatch):
    import geoml_math.rbf._chunked as chunked
    import geoml_math.rbf._hermite as hermite
    from geoml_math.testing import assert_same_surface

    whole = rbf.contour(rbf_grid(), name="ore")
    calls = []
    real = chunked.chunked_contour

    def spy(*args, **kwargs):
        calls.append(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(chunked, "chunked_contour", spy)
    monkeypatch.setattr(hermite, "_ONE_PIECE_NODES", 1000)
    blocks = rbf.contour(rbf_grid(), name="ore")
    assert [c["chunk"] for c in calls] == [hermite._DEFAULT_CONTOUR_CHUNK]
    assert_same_surface(whole.points, whole.triangles, blocks.points, blocks.triangles)


def octahedron_field(x):
    return 3.0 - np.abs(x).sum(axis=1)


@pytest.mark.parametrize("chunk", [1, 2, 3, (2, 5, 4)])
def test_contour_vertices_on_block_faces_change_nothing(chunk):
    from geoml_math.geometry import open_edges, signed_volume
    from geoml_math.rbf._chunked import chunked_contour
    from geoml_math.testing import assert_same_surface

    # integer nodes: the surface passes exactly through nodes on block faces
    axes = [np.arange(-4.0, 4.5, 0.5)] * 3
    whole = chunked_contour(octahedron_field, axes, chunk=1000)
    pieces = chunked_contour(octahedron_field, axes, chunk=chunk)
    assert_same_surface(whole.points, whole.triangles, pieces.points, pieces.triangles)
    assert open_edges(pieces.points, pieces.triangles) == 0 and pieces.closed
    # normals toward increasing field: inward, so the volume is negative
    assert signed_volume(pieces.points, pieces.triangles) == pytest.approx(-36.0)


def test_contour_in_chunks_of_a_field_missing_zero_is_empty():
    from geoml_math.rbf._chunked import chunked_contour

    axes = [np.linspace(0, 1, 5)] * 3
    out = chunked_contour(lambda x: 1.0 + x[:, 0], axes, chunk=2)
    assert out.points.shape == (0, 3) and out.triangles.shape == (0, 3)
    assert out.closed is False


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"grid": [np.linspace(0, 1, 4)] * 2}, ValueError, "3 axes"),
        ({"chunk": 0}, ValueError, "at least 1 cell"),
        ({"chunk": 2.5}, TypeError, "int or three ints"),
        ({"evaluate": 3.0}, TypeError, "evaluate must be callable"),
        ({"grid": [np.array([0.0, 1, 3])] * 3}, ValueError, "evenly spaced"),
    ],
)
def test_contour_in_chunks_refuses_bad_arguments(kwargs, error, match):
    from geoml_math.rbf._chunked import chunked_contour

    args = {"evaluate": octahedron_field, "grid": [np.linspace(-4, 4, 5)] * 3}
    args.update(kwargs)
    with pytest.raises(error, match=match):
        chunked_contour(args.pop("evaluate"), args.pop("grid"), **args)


# ------------------------------------------- the public methods dispatch here
def test_sheet_elevation_dispatches_a_dask_array():
    f = sheet_interpolator(*grid_sheet(4, 4, z=lambda x, y: x - y))
    q = np.array([[0.5, 0.5], [2.5, 1.0], [9.0, 9.0]])
    lazy = sheet_elevation(f, da.from_array(q, chunks=2))
    assert _blockwise.is_dask_array(lazy)
    np.testing.assert_array_equal(lazy.compute(scheduler="sync"), sheet_elevation(f, q))


def test_hermite_rbf_methods_dispatch_a_dask_array(rbf, rbf_queries):
    x = da.from_array(rbf_queries, chunks=(1000, 3))
    value, gradient = rbf.evaluate(x)
    lazy = [rbf(x), rbf.gradient(x), value, gradient]
    assert all(_blockwise.is_dask_array(a) for a in lazy)
    v, g = rbf.evaluate(rbf_queries)
    for out, want in zip(da.compute(*lazy, scheduler="sync"), [v, g, v, g]):
        np.testing.assert_array_equal(out, want)


def test_cubic_convolution_interpolate_dispatches_a_dask_array():
    interp, values, q = cubic_case(None)
    lazy = interp.interpolate(values, da.from_array(q, chunks=(500, 3)))
    assert _blockwise.is_dask_array(lazy)
    np.testing.assert_array_equal(
        lazy.compute(scheduler="sync"), interp.interpolate(values, q).numpy()
    )
