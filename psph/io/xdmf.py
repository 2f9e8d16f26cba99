"""XDMF sidecar (DIR/result.xmf) so that ParaView opens the frames directly:
a temporal collection of Polyvertex grids, one per frame, whose geometry
(XY) and attributes point into result.h5."""
from __future__ import annotations

from pathlib import Path

import h5py

SCALARS = ("rho", "p", "m", "kind", "gid")


def _item(h5name: str, path: str, shape: tuple[int, ...], dtype) -> str:
    number = "Int" if dtype.kind in "iu" else "Float"
    dims = " ".join(str(s) for s in shape)
    return (f'<DataItem Dimensions="{dims}" NumberType="{number}" Precision="{dtype.itemsize}" '
            f'Format="HDF">{h5name}:{path}</DataItem>')


def write_xdmf(h5_path: str | Path, xmf_path: str | Path | None = None) -> Path:
    """Write the sidecar for an existing (closed) result file; returns its path."""
    h5_path = Path(h5_path)
    xmf_path = Path(xmf_path) if xmf_path else h5_path.with_suffix(".xmf")
    name = h5_path.name
    grids = []
    with h5py.File(str(h5_path), "r") as f:
        for key in sorted(f["frames"]):
            g = f["frames"][key]
            n = g["x"].shape[0]
            base = f"/frames/{key}"
            attrs = [f'<Attribute Name="velocity" AttributeType="Vector" Center="Node">'
                     f'{_item(name, base + "/v", g["v"].shape, g["v"].dtype)}</Attribute>']
            attrs += [f'<Attribute Name="{s}" AttributeType="Scalar" Center="Node">'
                      f'{_item(name, f"{base}/{s}", g[s].shape, g[s].dtype)}</Attribute>'
                      for s in SCALARS]
            grids.append(
                f'<Grid Name="frame{key}" GridType="Uniform"><Time Value="{float(g.attrs["time"])!r}"/>'
                f'<Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>'
                f'<Geometry GeometryType="XY">{_item(name, base + "/x", g["x"].shape, g["x"].dtype)}</Geometry>'
                + "".join(attrs) + "</Grid>")
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0"><Domain>'
            '<Grid Name="psph" GridType="Collection" CollectionType="Temporal">\n'
            + "\n".join(grids) + "\n</Grid></Domain></Xdmf>\n")
    tmp = xmf_path.with_suffix(".xmf.tmp")
    tmp.write_text(text)
    tmp.replace(xmf_path)
    return xmf_path


def remove_xdmf(h5_path: str | Path) -> None:
    """Remove the sidecar of a result file that a run is about to rewrite
    (a fresh run, or a restart cutting it back): until the run writes it
    anew at its end, an old one would index frames the file no longer holds,
    and ParaView's readers fail on those (VTK's XDMF reader crashed)."""
    Path(h5_path).with_suffix(".xmf").unlink(missing_ok=True)


def main(argv: list[str] | None = None) -> int:
    """``python -m psph.io.xdmf RESULT.h5``: (re)write the sidecar of a
    result file, e.g. of a run that was killed before its end."""
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m psph.io.xdmf", description=main.__doc__)
    ap.add_argument("result", type=Path)
    args = ap.parse_args(argv)
    try:
        print(f"wrote {write_xdmf(args.result)}")
    except (OSError, KeyError) as exc:  # not a readable result file, or no /frames
        print(f"psph.io.xdmf: error: {args.result}: cannot index its frames "
              f"({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
