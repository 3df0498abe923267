"""One writer: a run's frames and a converter's (H5MDWriter) go through the same row appender and give the same file
layout: groups, links, datasets (dtype, shape, chunks, filters) and attributes."""
from __future__ import annotations

import h5py
import numpy as np

from ringlmp import Simulation, from_dict
from ringlmp.io.h5md import H5MDWriter, Trajectory, writer
from ringlmp.io.salvage import read_superblock

CREATOR = "h5md/creator"  # a converter records no ringlmp version


def layout_of(path) -> dict:
    """Every object of the file once (a hard link is visited under its first name): a dataset's dtype, shape,
    maxshape, chunks, compression, Fletcher32 and attributes, a group's attributes (type, shape, character set, and
    value but for /parameters' and the creator's); and the superblock version (libver)."""
    def attributes(node):
        described = {}
        for key, value in node.attrs.items():
            stored = node.attrs.get_id(key)
            kind = stored.get_type()
            cset = kind.get_cset() if kind.get_class() == h5py.h5t.STRING else None
            shown = None if node.name in ("/parameters", f"/{CREATOR}") else np.asarray(value).tolist()
            described[key] = (stored.dtype.str, stored.shape, cset, shown)
        return described

    found = {}

    def visit(name, node):
        if isinstance(node, h5py.Dataset):
            found[name] = (node.dtype.str, node.shape, node.maxshape, node.chunks, node.compression,
                           node.fletcher32, attributes(node))
        else:
            found[name] = attributes(node)

    with h5py.File(path, "r") as h5file:
        h5file.visititems(visit)
    return {"objects": found, "superblock": read_superblock(path).version}


def test_a_runs_frames_and_a_converters_share_the_writer_and_the_layout(tmp_path, monkeypatch):
    appended = []  # the frame index of every call of the one row appender
    row_appender = writer._append

    def counting(rows, index):
        appended.append(index)
        row_appender(rows, index)

    monkeypatch.setattr(writer, "_append", counting)
    config = from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3}, "gravity": {"enabled": False},
                        "run": {"orbits": 0.002, "output_interval": "0.002 orbits"}})
    with Simulation(config, tmp_path / "run", progress=False) as sim:
        sim.run()
    run_path = tmp_path / "run" / "trajectory.h5"
    assert appended == [0, 1]  # the start frame and the end frame

    recorded = Trajectory(run_path)
    with h5py.File(run_path, "r") as h5file:
        parameters = dict(h5file["parameters"].attrs)
        observables = {name: h5file[f"observables/{name}/value"][:] for name in h5file["observables"]}
    with H5MDWriter(tmp_path / "converted.h5", recorded.radius, recorded.mass, parameters, images=True) as converter:
        for index, frame in enumerate(recorded):
            converter.append(frame.step, frame.time, frame.positions_hill, frame.velocities_hill,
                             frame.angular_velocities_hill, frame.box_edges_hill, images_hill=frame.images_hill,
                             observables={name: values[index] for name, values in observables.items()})
    assert appended == [0, 1, 0, 1]
    assert layout_of(tmp_path / "converted.h5") == layout_of(run_path)
