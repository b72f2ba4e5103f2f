"""Benchmark: dyadic tilings, grow, and rotations against their peers.

Run as ``.venv/bin/python tests/benchmarks/bench_lattice.py [--quick]``.
Prints medians of several runs (seconds) and ratios, all measured in this
process on the same inputs; peers pay their own conversions inside the timer.

* dyadic_overlaps and dyadic_complement on random partial octrees of 1e5,
  3e5 and 1e6 cells (time per cell and per cell-log-cell, to show n log n),
  then one 1e6-cell octree in boxes of growing volume at a fixed cell count
  (time must not follow the volume).
* grow on a 100^3 grid of blocks (1e6 blocks, 8 corner ids each) against
  scipy.ndimage.binary_dilation of the same mask on the dense grid, the
  dense alternative the sparse design exists to avoid.
* rotation_matrix and angles_from_rotation_matrix for 1e6 angle triples
  against scipy.spatial.transform.Rotation (intrinsic 'ZXY').
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from scipy import ndimage
from scipy.spatial.transform import Rotation

from geoml_math.geometry import (
    angles_from_rotation_matrix,
    dyadic_complement,
    dyadic_overlaps,
    grow,
    rotation_matrix,
    sub_block_index,
)
from geoml_math.geometry._lattice import _HEX_CORNERS

COARSEST = 64  # six levels down to unit cells


def median_time(fn, repeat, *args):
    """Median wall time of ``fn(*args)`` over ``repeat`` runs."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def partial_octree(n_target, seed=0):
    """Random octree leaves over a grid of 64-cubes, cut to an ellipsoid.

    Each cube splits with probability 0.5 at every level (expected ~4780
    leaves per top cube); the leaves whose centre falls outside an ellipsoid
    filling the box are dropped, as a foreign file carries only its domain.
    Returns origin, size, shape.
    """
    rng = np.random.default_rng(seed)
    per_top = 4778.5 * 0.45  # expected leaves per cube, times the ellipsoid's share
    n_cubes = max(1.0, n_target / per_top)
    side = max(1, int(n_cubes ** (1 / 3)))
    n_top = (side, side, max(1, round(n_cubes / side**2)))
    shape = np.array(n_top) * COARSEST
    cells = sub_block_index(n_top) * COARSEST
    sizes = np.full(len(cells), COARSEST)
    leaves_o, leaves_s = [], []
    while len(cells):
        split = (sizes > 1) & (rng.random(len(cells)) < 0.5)
        leaves_o.append(cells[~split])
        leaves_s.append(sizes[~split])
        half = sizes[split] // 2
        cells = (
            cells[split][:, None, :] + half[:, None, None] * sub_block_index(2)[None]
        ).reshape(-1, 3)
        sizes = np.repeat(half, 8)
    origin = np.concatenate(leaves_o)
    size = np.concatenate(leaves_s)
    centre = (origin + size[:, None] / 2 - shape / 2) / (shape / 2)
    keep = (centre**2).sum(axis=1) < 1.0  # the ellipsoid filling the box
    return origin[keep].astype(np.int64), size[keep].astype(np.int64), shape


def bench_dyadic(targets, repeat):
    print("\n## dyadic tilings: partial random octrees (coarsest 64, unit cells)")
    print(
        f"{'cells':>9} {'box':>12} {'overlaps s':>11} {'complement s':>13} "
        f"{'gaps':>9} {'us/cell':>8} {'ns/(n log2 n)':>14}"
    )
    tree = None
    for target in targets:
        origin, size, shape = partial_octree(target)
        n = len(size)
        t_o = median_time(dyadic_overlaps, repeat, origin, size)
        t_c = median_time(dyadic_complement, repeat, origin, size, shape, COARSEST)
        gap_o, gap_s = dyadic_complement(origin, size, shape, COARSEST)
        total = int(
            (size.astype(object) ** 3).sum() + (gap_s.astype(object) ** 3).sum()
        )
        assert total == int(np.prod(shape.astype(object)))
        print(
            f"{n:>9} {'x'.join(map(str, shape)):>12} {t_o:>11.3f} {t_c:>13.3f} "
            f"{len(gap_s):>9} {1e6 * t_c / n:>8.2f} "
            f"{1e9 * t_c / (n * np.log2(n)):>14.1f}"
        )
        tree = origin, size, shape
    origin, size, shape = tree
    n = len(size)
    print(
        f"\n## the same {n} cells in ever larger boxes "
        "(coarsest = box side: one top cube)"
    )
    print(f"{'box side':>10} {'box volume':>12} {'complement s':>13} {'gaps':>8}")
    side = int(shape.max())
    side = 1 << (side - 1).bit_length()
    for k in range(0, 13, 4):
        big = side << k
        t_c = median_time(
            lambda big=big: dyadic_complement(origin, size, (big,) * 3, big), repeat
        )
        gap_o, gap_s = dyadic_complement(origin, size, (big, big, big), big)
        print(f"{big:>10} {float(big) ** 3:>12.3g} {t_c:>13.3f} {len(gap_s):>8}")


def block_grid(nx, ny, nz):
    ijk = sub_block_index((nx, ny, nz))
    corner = _HEX_CORNERS  # the library's VTK corner order
    node = ijk[:, None, :] + corner[None]
    return node[..., 0] + (nx + 1) * (node[..., 1] + (ny + 1) * node[..., 2])


def dense(marked, side, rings):
    """The dense peer: dilate the mask on the full box of blocks."""
    box = marked.reshape((side, side, side), order="F")
    structure = np.ones((3, 3, 3), dtype=bool)
    return ndimage.binary_dilation(box, structure, iterations=rings).ravel(order="F")


def bench_grow(side, repeat):
    print(f"\n## grow: {side}^3 = {side**3} blocks, 8 corners each, 0.1% marked")
    corners = block_grid(side, side, side)
    rng = np.random.default_rng(0)
    marked = rng.random(len(corners)) < 0.001
    print(f"{'rings':>6} {'grow s':>8} {'ndimage s':>10} {'ratio':>7} {'marked':>9}")
    for rings in (1, 3):
        t_g = median_time(grow, repeat, corners, marked, rings)

        t_d = median_time(dense, repeat, marked, side, rings)
        got = grow(corners, marked, rings)
        assert np.array_equal(got, dense(marked, side, rings))
        print(
            f"{rings:>6} {t_g:>8.3f} {t_d:>10.3f} {t_g / t_d:>7.2f} {int(got.sum()):>9}"
        )
    # the same blocks numbered as if in a 1e4^3 base lattice: ndimage would
    # need a 1e12-cell box, grow only re-ranks the ids
    sparse = corners * 10**4 + 7
    t_s = median_time(grow, repeat, sparse, marked, 1)
    print(f"  ids spread to ~1e12: grow {t_s:.3f} s (a dense box would be 1e12 cells)")


def bench_rotations(n, repeat):
    print(f"\n## rotations: {n} angle triples, against scipy Rotation ('ZXY')")
    rng = np.random.default_rng(0)
    az = rng.uniform(0, 360, n)
    dip = rng.uniform(0, 90, n)
    rake = rng.uniform(-90, 90, n)

    def ours_forward():
        return rotation_matrix(az, dip, rake)

    def scipy_forward():
        m = Rotation.from_euler("ZXY", np.c_[-az, -dip, rake], degrees=True)
        return m.as_matrix().transpose(0, 2, 1)

    mats = ours_forward()
    assert np.allclose(mats, scipy_forward(), atol=1e-14)

    def ours_inverse():
        return angles_from_rotation_matrix(mats)

    def scipy_inverse():
        e = Rotation.from_matrix(mats.transpose(0, 2, 1)).as_euler("ZXY", degrees=True)
        return np.mod(-e[:, 0], 360.0), -e[:, 1], e[:, 2]

    got = ours_inverse()
    ref = scipy_inverse()
    assert np.abs((got[0] - ref[0] + 180) % 360 - 180).max() < 1e-6
    print(f"{'step':>26} {'ours s':>8} {'scipy s':>8} {'ratio':>7}")
    for label, ours, theirs in (
        ("angles -> matrix", ours_forward, scipy_forward),
        ("matrix -> angles", ours_inverse, scipy_inverse),
    ):
        t_o = median_time(ours, repeat)
        t_s = median_time(theirs, repeat)
        print(f"{label:>26} {t_o:>8.3f} {t_s:>8.3f} {t_o / t_s:>7.2f}")
    print(
        "  (ours checks the matrices are proper rotations and folds into the "
        "canonical ranges; scipy does neither)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="smaller sizes")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    if args.quick:
        bench_dyadic([10**4, 3 * 10**4, 10**5], args.repeat)
        bench_grow(40, args.repeat)
        bench_rotations(10**5, args.repeat)
    else:
        bench_dyadic([10**5, 3 * 10**5, 10**6], args.repeat)
        bench_grow(100, args.repeat)
        bench_rotations(10**6, args.repeat)


if __name__ == "__main__":
    main()
