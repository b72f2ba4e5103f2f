"""The partition-of-unity Hermite fit (geoml_math.rbf._partition) against the dense one.

The dense reference is the very system the patches solve, assembled over all
the points at once (geoml_math.rbf._dense) and evaluated with the patch
kernel; that kernel is checked against the TensorFlow field HermiteRBF
evaluates with.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.spatial import cKDTree

from geoml_math import GeomlWarning
from geoml_math.rbf._dense import assemble, solve_dense
from geoml_math.rbf._partition import fit_partition, plan_patches, thin_rows
from geoml_math.rbf._partition_eval import (
    patch_field,
    wendland_columns,
    wendland_weight,
)

MINE = np.array([5.5e5, 6.0e6, 1.2e3])


def torus(n, seed=0, big=1.0, small=0.4):
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0, 2 * np.pi, (2, n))
    ring = big + small * np.cos(v)
    pts = np.column_stack([ring * np.cos(u), ring * np.sin(u), small * np.sin(v)])
    nrm = np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])
    return pts, nrm


def sphere(n):
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azim = np.pi * (1.0 + 5.0**0.5) * i
    p = np.column_stack(
        [np.cos(azim) * np.sin(polar), np.sin(azim) * np.sin(polar), np.cos(polar)]
    )
    return p, p.copy()


def working(pts, nrm):
    """The class's working frame: centred, divided by the largest extent."""
    mean = pts.mean(axis=0)
    scale = float(np.ptp(pts, axis=0).max())
    return (pts - mean) / scale, nrm * scale


def dense_fit(w, g):
    """The dense Hermite fit of zero values with gradients g at w, as one patch."""
    n, d = w.shape
    b = np.concatenate([np.zeros(n), g.reshape(-1), np.zeros(d + 1)])
    x = solve_dense(lambda: assemble(w, w, "cubic"), b)
    return (w, x[:n], w, x[n : n + n * d].reshape(n, d), x[-(d + 1) :], True)


@pytest.fixture(
    scope="module",
    params=[("torus", 0), ("sphere", 0), ("torus", 200)],
    ids=["torus", "sphere", "torus-coarse"],
)
def body(request):
    from threadpoolctl import threadpool_limits

    shape, coarse = request.param
    pts, nrm = torus(1000) if shape == "torus" else sphere(1000)
    w, g = working(pts, nrm)
    with threadpool_limits(1):
        dense = dense_fit(w, g)
        part = fit_partition(
            w, np.zeros(len(w)), w, g, patch_size=500, n_jobs=1, coarse=coarse
        )
    assert (part.coarse is not None) == (coarse > 0)
    return w, g, dense, part


def near_and_far(w, g, seed=1):
    """Points off the data along the normals, and scattered over the box."""
    rng = np.random.default_rng(seed)
    unit = g / np.linalg.norm(g, axis=1, keepdims=True)
    off = w + rng.uniform(-0.1, 0.1, (len(w), 1)) * unit
    return np.vstack([off, rng.uniform(-0.6, 0.6, (5000, w.shape[1]))])


def test_partition_matches_dense_near_the_data(body):
    w, g, dense, part = body
    assert part.n_patches >= 8  # the seams are really there
    q = near_and_far(w, g)
    vd, gd = patch_field(q, dense, "cubic")
    vp, gp = part.evaluate_with_gradient(q)
    dist = cKDTree(w).query(q)[0]
    near = dist < 0.02  # half the data spacing (1e3 points on a unit body)
    assert near.sum() > 200
    assert np.abs(vp - vd)[near].max() < 1e-3  # the domain's scale is 1
    band = dist < 0.1
    assert np.array_equal(np.sign(vp[band]), np.sign(vd[band]))
    # the gradient follows: at the data it is the normal given
    vp0, gp0 = part.evaluate_with_gradient(w)
    assert np.abs(vp0).max() < 1e-8
    assert np.abs(gp0 - g).max() < 1e-6 * np.abs(g).max()
    assert np.abs(gp - gd)[near].max() < 0.1 * np.abs(g).max()


def test_a_coarse_level_cuts_the_error_away_from_the_data():
    from threadpoolctl import threadpool_limits

    w, g = working(*torus(1000))
    with threadpool_limits(1):
        dense = dense_fit(w, g)
        fits = [
            fit_partition(w, np.zeros(len(w)), w, g, patch_size=500, n_jobs=1, coarse=m)
            for m in (0, 200)
        ]
    rng = np.random.default_rng(13)
    unit = g / np.linalg.norm(g, axis=1, keepdims=True)
    off = w + rng.choice([-0.05, 0.05], (len(w), 1)) * unit  # 0.05 of the scale
    vd, _ = patch_field(off, dense, "cubic")
    plain, two = (np.abs(f.evaluate(off) - vd).max() for f in fits)
    assert two < plain / 4  # measured: 1.2e-2 -> 6.6e-4
    assert len(fits[1].coarse[0]) <= 200
    # the patches fit what the coarse field leaves: the sum passes the data
    v0, g0 = fits[1].evaluate_with_gradient(w)
    assert np.abs(v0).max() < 1e-8 and np.abs(g0 - g).max() < 1e-6 * np.abs(g).max()


def test_thin_rows_spreads_at_most_m_rows_over_the_data():
    rng = np.random.default_rng(14)
    x = np.vstack([rng.random((5000, 3)), rng.random((5000, 3)) * 0.01])  # a clump
    for m in (1, 50, 400):
        rows = thin_rows(x, m)
        assert 0 < len(rows) <= m and np.array_equal(rows, np.unique(rows))
        if m >= 50:  # the clump (half the rows) gets a few, not half
            assert (rows >= 5000).sum() < len(rows) / 4
            assert cKDTree(x[rows]).query(x)[0].max() < 4.0 / m ** (1 / 3)
    assert np.array_equal(thin_rows(x[:30], 400), np.arange(30))
    assert np.array_equal(thin_rows(x, 50), thin_rows(x, 50))


def test_patch_kernel_is_the_tf_field():
    import tensorflow as tf

    from geoml_math.rbf._tf_system import field

    rng = np.random.default_rng(3)
    x, y = rng.random((40, 3)), rng.random((30, 3))
    alpha, beta, drift = rng.random(40), rng.random((30, 3)), rng.random(4)
    u = np.vstack([x[:3], y[:3], rng.random((50, 3))])  # on centres too

    def tf_field(gc, b, basis):
        t = lambda a: None if a is None else tf.constant(a)  # noqa: E731
        v, gr = field(t(u), t(x), t(alpha), t(gc), t(b), t(drift), basis=basis)
        return v.numpy(), gr.numpy()

    same_beta = rng.random((40, 3))
    cases = [
        ((x, alpha, y, beta, drift, False), (y, beta, "cubic")),
        ((x, alpha, x, same_beta, drift, True), (x, same_beta, "cubic")),
        ((x, alpha, None, None, drift, False), (None, None, "thin_plate")),
        ((x, alpha, None, None, drift, False), (None, None, "linear")),
    ]
    for patch, (gc, b, basis) in cases:
        v, gr = patch_field(u, patch, basis)
        vt, gt = tf_field(gc, b, basis)
        assert np.allclose(v, vt, rtol=0, atol=1e-12 * np.abs(vt).max())
        assert np.allclose(gr, gt, rtol=0, atol=1e-12 * np.abs(gt).max())


def test_wendland_weight_is_c2_with_its_gradient():
    rng = np.random.default_rng(0)
    u = rng.uniform(-1.2, 1.2, (500, 3))
    w, dw = wendland_weight(u)
    inner = np.clip(u, -1.0, 1.0).T
    assert np.array_equal(wendland_columns(inner, need_gradient=False)[0], w)
    assert wendland_columns(inner, need_gradient=False)[1] is None
    assert (w[np.abs(u).max(axis=1) >= 1] == 0).all()
    assert (w[np.abs(u).max(axis=1) < 1] > 0).all()
    e = 1e-6
    num = np.column_stack(
        [
            (wendland_weight(u + e * k)[0] - wendland_weight(u - e * k)[0]) / (2 * e)
            for k in np.eye(3)
        ]
    )
    assert np.abs(num - dw).max() < 1e-8
    # value, slope and curvature vanish at the support's face: C2 across it
    t = np.array([[1.0 - 1e-4, 0.2, -0.3]])
    assert wendland_weight(t)[0][0] < 1e-14
    assert np.abs(wendland_weight(t)[1]).max() < 1e-9


def test_value_and_gradient_are_continuous_across_the_seams(body):
    w, g, _, part = body
    rng = np.random.default_rng(5)
    h = 5e-8
    jumps_v, jumps_g, own = [], [], []
    for i in rng.choice(part.n_patches, size=min(12, part.n_patches), replace=False):
        c, s = part.leaf_centres[i], part.supports[i]
        axis = int(rng.integers(3))
        # points on the face of patch i's support, near the data
        face = w[np.abs(w - c).max(axis=1) < s][:20].copy()
        if not len(face):
            continue
        face[:, axis] = c[axis] + s
        face = face[np.abs(face).max(axis=1) < 0.55]  # inside the root cube
        if not len(face):
            continue
        step = np.zeros(3)
        step[axis] = h
        v1, g1 = part.evaluate_with_gradient(face - step)
        v2, g2 = part.evaluate_with_gradient(face + step)
        jumps_v.append(np.abs(v2 - v1).max())
        jumps_g.append(np.abs(g2 - g1).max())
        # what a cut would leave: patch i's own field against the blend
        own.append(
            np.abs(patch_field((face - c) / s, part.patches[i], "cubic")[0] - v1).max()
        )
    assert len(jumps_v) >= 6
    scale = np.abs(g).max()
    assert max(jumps_v) < 10 * h * scale
    assert max(jumps_g) < 1e-3 * scale
    assert max(own) > 1e3 * max(jumps_v)  # the blend, not luck, joins them


def test_every_point_of_the_box_is_covered_and_beyond_it_answered():
    w, g = working(*torus(600, seed=2))
    part = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300, n_jobs=1)
    leaf_c, leaf_h, support = plan_patches(w, w, patch_size=300, min_values=12)
    assert (support >= 1.3 * leaf_h).all()
    # the leaves tile the root cube: their volumes add up to it
    root = 0.5 * np.ptp(w, axis=0).max() * 1.2
    assert np.isclose(((2 * leaf_h) ** 3).sum(), (2 * root) ** 3)
    far = np.array([[3.0, 0.0, 0.0], [0.0, -2.0, 1.0]])
    v, gr = part.evaluate_with_gradient(far)
    assert np.isfinite(v).all() and np.isfinite(gr).all()
    assert (v > 0).all()  # outside the torus, its normals point outward


def _closed_contour(part, lo, hi, n=48):
    from geoml_math.adapters._marching import marching_cubes

    from geoml_math.geometry import edge_defects

    ax = np.linspace(lo, hi, n)
    nodes = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), axis=-1).reshape(-1, 3)
    vol = part.evaluate(nodes).reshape(n, n, n)
    step = float(ax[1] - ax[0])
    verts, faces = marching_cubes(vol, spacing=(step,) * 3)
    return len(faces), edge_defects(verts + lo, faces)


def test_contour_of_a_torus_is_closed_across_the_seams():
    w, g = working(*torus(1500, seed=4))
    part = fit_partition(w, np.zeros(len(w)), w, g, patch_size=400, n_jobs=1)
    assert part.n_patches >= 16
    faces, (open_count, reversed_count) = _closed_contour(part, -0.6, 0.6)
    assert faces > 1000
    assert (open_count, reversed_count) == (0, 0)


def test_contour_of_a_lens_at_mine_grid_coordinates_is_closed():
    # a lens: the intersection of two balls, sampled on its two caps
    p, _ = sphere(1600)
    top = p[p[:, 2] > 0.6] * [1, 1, 1] - [0, 0, 0.6]
    lens = np.vstack([top, top * [1, 1, -1]]) * [300.0, 200.0, 60.0]
    nrm = np.vstack([p[p[:, 2] > 0.6], p[p[:, 2] > 0.6] * [1, 1, -1]])
    nrm = nrm / [300.0, 200.0, 60.0]  # the normals of the stretched caps
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    w, g = working(lens + MINE, nrm)
    assert np.abs(w).max() < 0.6  # centred in the working frame
    part = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300, n_jobs=1)
    assert part.n_patches >= 8
    faces, defects = _closed_contour(part, -0.6, 0.6)
    assert faces > 500
    assert defects == (0, 0)


def test_process_pool_gives_the_serial_fit():
    w, g = working(*torus(800, seed=6))
    one = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300, n_jobs=1)
    two = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300, n_jobs=2)
    assert one.n_patches == two.n_patches > 4
    for a, b in zip(one.patches, two.patches):
        assert np.array_equal(a[1], b[1]) and np.array_equal(a[3], b[3])


def test_dask_client_gives_the_local_fit():
    distributed = pytest.importorskip("distributed")
    w, g = working(*torus(500, seed=7))
    local = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300, n_jobs=1)
    with distributed.Client(processes=False, n_workers=1, threads_per_worker=2) as cl:
        with distributed.get_task_stream(cl) as stream:
            on_dask = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300)
    # the patches were solved by the client's workers, not locally
    assert any("solve_patches" in task["key"] for task in stream.data)
    assert local.n_patches == on_dask.n_patches > 4
    for a, b in zip(local.patches, on_dask.patches):
        for k in (1, 3, 4):  # alpha, beta, drift: bit for bit
            assert np.array_equal(a[k], b[k])
    q = near_and_far(w, g)
    v1, g1 = local.evaluate_with_gradient(q)
    v2, g2 = on_dask.evaluate_with_gradient(q)
    assert np.array_equal(v1, v2) and np.array_equal(g1, g2)
    with pytest.raises(ValueError, match="use_dask=True"):
        fit_partition(w, np.zeros(len(w)), w, g, use_dask=True)


def test_values_only_with_off_surface_points():
    # thin-plate: values only (the class's off-surface points), 2-D circle
    t = np.linspace(0, 2 * np.pi, 400, endpoint=False)
    ring = np.column_stack([np.cos(t), np.sin(t)]) * 0.4
    c = np.vstack([ring, ring * 1.05, ring * 0.95])
    v = np.concatenate([np.zeros(400), np.full(400, 0.02), np.full(400, -0.02)])
    for coarse in (0, 100):
        part = fit_partition(
            c, v, basis="thin_plate", patch_size=200, n_jobs=1, coarse=coarse
        )
        assert part.n_patches >= 4 and (part.coarse is None) == (coarse == 0)
        assert np.abs(part.evaluate(c) - v).max() < 1e-8
        inside = part.evaluate(np.array([[0.0, 0.0], [0.1, 0.1]]))
        assert (inside < 0).all()


def test_bad_arguments_are_named():
    w, g = working(*sphere(50))
    z = np.zeros(len(w))
    with pytest.raises(ValueError, match="overlap"):
        fit_partition(w, z, w, g, overlap=1.0)
    with pytest.raises(ValueError, match="basis 'cubic'"):
        fit_partition(w, z, w, g, basis="linear")
    with pytest.raises(ValueError, match="values"):
        fit_partition(w, z[:-1], w, g)
    with pytest.raises(ValueError, match="together"):
        fit_partition(w, z, w, None)
    with pytest.raises(ValueError, match="finite"):
        fit_partition(w, z, w, g * np.nan)
    with pytest.raises(ValueError, match="patch_size"):
        fit_partition(w, z, w, g, patch_size=3)
    with pytest.raises(ValueError, match="coarse"):
        fit_partition(w, z, w, g, coarse=-1)


def test_a_patch_that_warns_is_counted_once():
    # two copies of a point with one value: each patch holding both is singular
    w, g = working(*sphere(300))
    c = np.vstack([w, w[:1]])
    z = np.zeros(len(c))
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        fit_partition(c, z, w, g, patch_size=300, n_jobs=1)
    ours = [x for x in seen if issubclass(x.category, GeomlWarning)]
    assert len(ours) == 1 and "partition patches" in str(ours[0].message)


def test_blocks_and_threads_give_the_field_point_by_point():
    w, g = working(*torus(600, seed=8))
    part = fit_partition(w, np.zeros(len(w)), w, g, patch_size=300, n_jobs=1)
    x = np.random.default_rng(9).uniform(-0.6, 0.6, (2**16 + 500, 3))
    v2, g2 = part.evaluate_with_gradient(x, n_threads=2)
    v1, g1 = part.evaluate_with_gradient(x, n_threads=1)
    assert np.array_equal(v1, v2) and np.array_equal(g1, g2)
    few = np.random.default_rng(10).choice(len(x), 300, replace=False)
    vf, gf = part.evaluate_with_gradient(x[few])
    assert np.allclose(vf, v1[few], rtol=0, atol=1e-12)
    assert np.allclose(gf, g1[few], rtol=0, atol=1e-10)
    assert np.allclose(part.evaluate(x[few]), vf, rtol=0, atol=1e-12)
    assert np.array_equal(part.gradient(x[few]), gf)


# --------------------------------------------------------------------------
# the class: HermiteRBF(solver=...)
# --------------------------------------------------------------------------


def test_the_class_with_the_partition_passes_through_the_points_and_agrees_in_sign():
    from geoml_math.rbf import HermiteRBF

    pts, nrm = torus(400, seed=3)
    pts = pts * 100.0 + MINE  # mine-grid coordinates: the class centres them
    dense = HermiteRBF(pts, normals=nrm, solver="dense")
    part = HermiteRBF(pts, normals=nrm, solver="partition")
    assert part._pu is not None and len(part._pu.patches) > 1  # seams to cross
    scale = 100.0 * 2.8  # the body's extent
    np.testing.assert_allclose(part(pts), 0.0, atol=1e-8 * scale)
    rng = np.random.default_rng(4)
    off = pts + nrm * rng.choice([-10.0, 10.0], (len(pts), 1))  # 0.036 of it
    np.testing.assert_array_equal(np.sign(part(off)), np.sign(dense(off)))
    assert np.abs(part(pts + nrm * 1.0) - dense(pts + nrm * 1.0)).max() < 1e-2 * scale


def test_the_class_partition_is_the_dense_field_to_1e_3_up_to_a_tenth_of_the_scale():
    # issue 17's accuracy target through the class: HermiteRBF's partition
    # (with its coarse level, PARTITION_COARSE spread constraints) within
    # 1e-3 of the scale of the dense field at 0.05 and 0.1 of the scale from
    # the data (measured 6.9e-5 and 1.9e-4; 2.7e-3 and 1.6e-2 without the
    # coarse level), the same sign there, through the data
    from threadpoolctl import threadpool_limits

    from geoml_math.rbf import HermiteRBF
    from geoml_math.rbf._hermite import PARTITION_COARSE

    pts, nrm = torus(1000)
    pts = pts * 100.0 + MINE
    with threadpool_limits(1):
        dense = HermiteRBF(pts, normals=(pts, nrm), solver="dense")
        part = HermiteRBF(pts, normals=(pts, nrm), solver="partition")
    assert part._pu.coarse is not None
    assert 0 < len(part._pu.coarse[0]) <= PARTITION_COARSE < len(pts)
    scale = float(np.ptp(pts, axis=0).max())
    rng = np.random.default_rng(5)
    for frac in (0.05, 0.1):
        off = pts + nrm * rng.choice([-frac, frac], (len(pts), 1)) * scale
        vp, vd = part(off), dense(off)
        assert np.abs(vp - vd).max() < 1e-3 * scale
        np.testing.assert_array_equal(np.sign(vp), np.sign(vd))
    assert np.abs(part(pts)).max() < 1e-8 * scale


def test_auto_is_dense_while_the_matrix_is_small():
    from geoml_math.rbf import HermiteRBF

    pts, nrm = sphere(50)
    auto = HermiteRBF(pts, normals=nrm)
    assert auto._pu is None
    np.testing.assert_array_equal(
        auto(pts[:5] * 1.5), HermiteRBF(pts, normals=nrm, solver="dense")(pts[:5] * 1.5)
    )


@pytest.mark.parametrize("bad", ["Partition", "", None, 1, "lu"])
def test_an_unknown_solver_is_a_value_error_naming_it(bad):
    from geoml_math.rbf import HermiteRBF

    pts, nrm = sphere(20)
    with pytest.raises(ValueError, match="solver must be one of"):
        HermiteRBF(pts, normals=nrm, solver=bad)


def _lens_at_mine_grid():
    """A lens (two spherical caps) of 300 x 200 x 60 m at mine-grid coordinates."""
    p, _ = sphere(1600)
    top = p[p[:, 2] > 0.6] - [0, 0, 0.6]
    lens = np.vstack([top, top * [1, 1, -1]]) * [300.0, 200.0, 60.0]
    nrm = np.vstack([p[p[:, 2] > 0.6], p[p[:, 2] > 0.6] * [1, 1, -1]])
    nrm = nrm / [300.0, 200.0, 60.0]
    return lens + MINE, nrm / np.linalg.norm(nrm, axis=1, keepdims=True)


@pytest.mark.parametrize("shape", ["torus", "lens"])
def test_chunked_contour_uses_the_patches_of_each_block_and_is_closed(shape):
    from geoml_math.geometry import edge_defects
    from geoml_math.rbf import HermiteRBF

    if shape == "torus":
        pts, nrm = torus(1500, seed=4)
        pts = pts * 100.0 + MINE
    else:
        pts, nrm = _lens_at_mine_grid()
    model = HermiteRBF(pts, normals=nrm, solver="partition")
    pu = model._pu
    assert pu.n_patches >= 8
    touched, calls = [], []
    patch = pu._patch

    def spy(u, i, need_gradient):
        calls[-1].add(i)
        return patch(u, i, need_gradient)

    evaluate = pu.evaluate_with_gradient

    def per_call(x, need_gradient=True, n_threads=None):
        calls.append(set())
        out = evaluate(x, need_gradient, n_threads)
        touched.append(calls[-1])
        return out

    pu._patch, pu.evaluate_with_gradient = spy, per_call
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    pad = 0.08 * (hi - lo).max()
    axes = [np.linspace(a - pad, b + pad, 40) for a, b in zip(lo, hi)]
    surface = model.contour(axes, chunk=13)  # 3 x 3 x 3 blocks, seams inside
    del pu._patch, pu.evaluate_with_gradient
    blocks = touched[:27]  # the node values, block by block, then normals
    assert len(blocks) == 27
    # each block asks only the patches whose supports reach it
    assert max(len(b) for b in blocks) < pu.n_patches
    assert len(set().union(*blocks)) > max(len(b) for b in blocks)
    assert surface.closed and len(surface.triangles) > 1000
    assert edge_defects(surface.points, surface.triangles) == (0, 0)
    one = model.contour(axes)  # one piece: the same surface
    assert len(one.triangles) == len(surface.triangles)


def test_the_partition_takes_normals_as_directions_and_refuses_a_zero_one():
    # the unit-length and zero-normal rules hold whatever the solver
    from geoml_math.rbf import HermiteRBF

    pts, nrm = torus(400, seed=3)
    pts = pts * 100.0 + MINE
    unit = HermiteRBF(pts, normals=nrm, solver="partition")
    assert unit._pu is not None and unit._pu.n_patches > 1
    lengths = np.random.default_rng(11).uniform(0.01, 100.0, (len(pts), 1))
    probe = pts + np.random.default_rng(12).normal(scale=15.0, size=pts.shape)
    v0, g0 = unit.evaluate(probe)
    for normals in (nrm * lengths, (pts, 3.0 * nrm)):
        v, gr = HermiteRBF(pts, normals=normals, solver="partition").evaluate(probe)
        np.testing.assert_allclose(v, v0, rtol=0, atol=1e-9 * 280.0)
        np.testing.assert_allclose(gr, g0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(unit.gradient(pts), nrm, atol=1e-6)
    zero = nrm.copy()
    zero[7] = 0.0
    with pytest.raises(ValueError, match="normals row 7 has zero length"):
        HermiteRBF(pts, normals=zero, solver="partition")
    partly = nrm.copy()
    partly[9, 1] = np.nan
    with pytest.raises(ValueError, match="normals row 9 is partly NaN"):
        HermiteRBF(pts, normals=partly, solver="partition")


def test_box_counts_are_the_points_in_each_box_of_cells():
    from geoml_math.rbf._partition_eval import box_counts

    rng = np.random.default_rng(15)
    for d, g in ((2, 7), (3, 5)):
        key = rng.integers(0, g**d, 400)
        start = np.zeros(g**d + 1, dtype=np.int64)
        np.cumsum(np.bincount(key, minlength=g**d), out=start[1:])
        first = rng.integers(0, g, (60, d))
        last = np.minimum(first + rng.integers(0, 4, (60, d)), g - 1)
        cells = np.array(np.unravel_index(key, (g,) * d)).T
        brute = [
            ((cells >= a) & (cells <= b)).all(axis=1).sum() for a, b in zip(first, last)
        ]
        assert np.array_equal(box_counts(start, g, d, first, last), brute)
