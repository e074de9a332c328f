#!/usr/bin/env python3
"""VTK SurfaceNets3D on a label image, in memory: the peer figure of scripts/bench.sh.

usage: surfacenets_bench.py IMAGE.inr[.gz] [RUNS]

Reads the INR (or INR.GZ) label image with numpy (not timed), hands it to
vtkSurfaceNets3D (every label but the background, triangles, the filter's default
smoothing; one thread, as VTK runs it) and prints the median seconds of RUNS runs (3) as
`SURFACENETS <seconds> <triangles>`. Needs `pip install vtk numpy` (a venv is fine).
"""

import gzip
import statistics
import sys
import time

import numpy as np
import vtk
from vtk.util import numpy_support

DTYPES = {("unsigned fixed", 8): np.uint8, ("unsigned fixed", 16): np.uint16,
          ("unsigned fixed", 32): np.uint32, ("signed fixed", 16): np.int16,
          ("signed fixed", 32): np.int32}


def read_inr(path):
    """The INR label image as a (z, y, x) array, its voxel size (x, y, z)."""
    opener = gzip.open if path.endswith(".gz") else open
    with opener(path, "rb") as f:
        raw = f.read()
    end = raw.index(b"##}\n") + 4
    fields = {}
    for line in raw[:end].decode("latin-1").splitlines():
        if "=" in line:
            key, value = line.split("=", 1)
            fields[key.strip()] = value.strip()
    dims = [int(fields[k]) for k in ("XDIM", "YDIM", "ZDIM")]
    dtype = np.dtype(DTYPES[(fields.get("TYPE", "unsigned fixed"), int(fields["PIXSIZE"].split()[0]))])
    if fields.get("CPU", "decm") in ("sun", "sgi"):
        dtype = dtype.newbyteorder(">")
    count = dims[0] * dims[1] * dims[2]
    data = np.frombuffer(raw, dtype=dtype, count=count, offset=end)
    spacing = [float(fields.get(k, 1.0)) for k in ("VX", "VY", "VZ")]
    return data.reshape(dims[2], dims[1], dims[0]), spacing


def image_data(labels, spacing):
    """A vtkImageData over the label array (x fastest, as VTK expects)."""
    image = vtk.vtkImageData()
    nz, ny, nx = labels.shape
    image.SetDimensions(nx, ny, nz)
    image.SetSpacing(*spacing)
    flat = np.ascontiguousarray(labels.astype(np.uint32 if labels.dtype.itemsize > 2 else labels.dtype)).ravel()
    array = numpy_support.numpy_to_vtk(flat, deep=True)
    image.GetPointData().SetScalars(array)
    return image


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    runs = int(sys.argv[2]) if len(sys.argv) > 2 else 3
    labels, spacing = read_inr(sys.argv[1])
    background = 1 if (labels == 1).any() else 0
    cells = np.unique(labels)
    cells = cells[cells != background]
    image = image_data(labels, spacing)
    times, triangles = [], 0
    for _ in range(runs):
        nets = vtk.vtkSurfaceNets3D()
        nets.SetInputData(image)
        nets.SetBackgroundLabel(background)
        nets.SetOutputMeshTypeToTriangles()
        nets.SetNumberOfLabels(len(cells))
        for i, label in enumerate(cells):
            nets.SetLabel(i, float(label))
        start = time.perf_counter()
        nets.Update()
        times.append(time.perf_counter() - start)
        triangles = nets.GetOutput().GetNumberOfCells()
    print(f"SURFACENETS {statistics.median(times):.4f} {triangles}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
