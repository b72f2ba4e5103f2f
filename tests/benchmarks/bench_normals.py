"""Benchmark: point_normals with orientation against VTK and Open3D.

Run: ``.venv/bin/python tests/benchmarks/bench_normals.py [--n 100000]``

The input is a wavy closed surface (a sphere of radius 100 with bumps, at
mine-grid coordinates) sampled at ``n`` points.  Each engine estimates
normals from 12 neighbours and orients them consistently:

* ``point_normals(points, k=12)``: PCA normals, MST sign propagation from
  the most curved point of each piece ("concave").
* VTK ``vtkPCANormalEstimation`` through pyvista, sample size 13 (VTK counts
  the point itself), ``SetNormalOrientationToGraphTraversal``.
* Open3D ``estimate_normals(KDTreeSearchParamKNN(12))`` then
  ``orient_normals_consistent_tangent_plane(12)``, if Open3D imports (it needs
  ``libusb-1.0``; the ``libusb-package`` wheel provides one, loaded first).
  Open3D is single precision in places, so its points are centred first,
  inside the timer.

Every engine pays its own conversions inside the timer.  Times are medians
of several runs in this process, run round-robin so that the engines share
the machine's load; wall-clock and CPU (``process_time``, summed over
threads: VTK's SMP backend here is sequential, Open3D may use OpenMP) seconds
are both given.  The ratios are time / time of ``point_normals``.  The
last column is the fraction of normals pointing outward of the body (0 or
1 is consistent; "concave" points inward on a convex body).
"""

from __future__ import annotations

import argparse
import sys
import warnings

import numpy as np
from _timing import interleaved

from geoml_math.geometry import point_normals

OFFSET = np.array([6.2e6, 7.1e6, 350.0])


def bumpy_sphere(n, seed=0):
    rng = np.random.default_rng(seed)
    u = rng.normal(size=(n, 3))
    u /= np.linalg.norm(u, axis=1)[:, None]
    r = 100.0 * (1.0 + 0.1 * np.sin(3 * u[:, 0]) * np.cos(4 * u[:, 1]))
    return u * r[:, None] + OFFSET, u


def ours(points):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a dense sample may read as flat
        return point_normals(points, k=12)


def vtk_pca(points):
    import pyvista as pv
    import vtk

    cloud = pv.PolyData(points)
    f = vtk.vtkPCANormalEstimation()
    f.SetInputData(cloud)
    f.SetSampleSize(13)
    f.SetNormalOrientationToGraphTraversal()
    f.Update()
    return np.asarray(pv.wrap(f.GetOutput()).point_data["PCANormals"])


def open3d_module():
    try:
        import ctypes

        import libusb_package

        ctypes.CDLL(str(libusb_package.get_library_path()), mode=ctypes.RTLD_GLOBAL)
    except (ImportError, OSError):
        pass
    try:
        import open3d
    except ImportError as exc:
        print(f"open3d not importable ({exc}): peer skipped")
        return None
    return open3d


def open3d_normals(o3d, points):
    pc = o3d.geometry.PointCloud()
    pc.points = o3d.utility.Vector3dVector(points - points.mean(axis=0))
    pc.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(12))
    pc.orient_normals_consistent_tangent_plane(12)
    return np.asarray(pc.normals)


def outward(normals, u):
    return float(np.mean(np.einsum("ij,ij->i", normals, u) > 0))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    points, u = bumpy_sphere(args.n)

    names = ["geoml_math point_normals (concave)"]
    fns = [lambda: ours(points)]
    ours(points[:1000])  # warm up imports
    try:
        vtk_pca(points[:1000])
        names.append("VTK vtkPCANormalEstimation + graph")
        fns.append(lambda: vtk_pca(points))
    except ImportError as exc:
        print(f"pyvista/vtk not importable ({exc}): peer skipped")
    o3d = open3d_module()
    if o3d is not None:
        open3d_normals(o3d, points[:1000])
        names.append("Open3D estimate_normals + tangent plane")
        fns.append(lambda: open3d_normals(o3d, points))
    wall, cpu, out = interleaved(fns, args.repeat)

    print(f"n = {args.n}, k = 12, median of {args.repeat} runs (round-robin)")
    print(f"{'engine':<42} {'wall s':>8} {'cpu s':>8} {'wall x':>7} {'cpu x':>7} "
          f"{'outward':>8}")  # fmt: skip
    for name, w, c, normals in zip(names, wall, cpu, out):
        print(f"{name:<42} {w:>8.3f} {c:>8.3f} {w / wall[0]:>7.2f} "
              f"{c / cpu[0]:>7.2f} {outward(normals, u):>8.3f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
