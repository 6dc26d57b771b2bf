#!/usr/bin/env python3
"""Read a .vtu file with meshio and summarise its point data as JSON.

Usage: python3 tests/read_vtu.py FILE.vtu

Prints {"points": N, "points_sum": S, "cells": C, "fields": {name: [components, sum], ...}},
S the sum of every point coordinate and C the number of cells. Used by tests/suite/vtk_meshio.rs to
check that our VTK writer produces files a third-party reader understands.
Exit status 3 means meshio is not installed.
"""

import json
import sys

try:
    import meshio
except ImportError:
    print("meshio is not installed: pip install meshio", file=sys.stderr)
    sys.exit(3)


def main() -> None:
    if len(sys.argv) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        sys.exit(2)
    mesh = meshio.read(sys.argv[1])
    fields = {}
    for name, values in mesh.point_data.items():
        components = 1 if values.ndim == 1 else int(values.shape[1])
        # float() of a float64 sum keeps full precision; json prints floats with repr.
        fields[name] = [components, float(values.astype("float64").sum())]
    summary = {
        "points": int(len(mesh.points)),
        "points_sum": float(mesh.points.astype("float64").sum()),
        "cells": int(sum(len(block.data) for block in mesh.cells)),
        "fields": fields,
    }
    print(json.dumps(summary))


if __name__ == "__main__":
    main()
