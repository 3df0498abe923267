"""The H5MD layout's image element and unit attributes (H5MD 1.1 and its units module), and files without them."""
from __future__ import annotations

import re

import h5py
import numpy as np
import pytest

from ringlmp.io import h5md
from ringlmp.io.h5md import Trajectory, TrajectoryError

from ring_synthetic import box_edges

N_FRAMES, N_PARTICLES = 4, 30
UNITS = {"particles/ring/position/value": "m", "particles/ring/velocity/value": "m s-1",
         "particles/ring/angular_velocity/value": "rad s-1", "particles/ring/box/edges/value": "m",
         "particles/ring/radius": "m", "particles/ring/mass": "kg",
         **{f"observables/{name}/value": unit for name, (_shape, unit) in h5md.OBSERVABLES.items()}}
DIMENSIONLESS = ("step", "particles/ring/id/value", "particles/ring/image/value")
UNIT_FACTOR = re.compile(r"[A-Za-z]+([+-][1-9][0-9]*)?")  # the units module: a symbol and a signed power


@pytest.fixture
def with_images(write_trajectory):
    rng = np.random.default_rng(2)
    positions = (rng.random((N_FRAMES, N_PARTICLES, 3)) - 0.5) * [100.0, 80.0, 10.0]
    images = rng.integers(-4, 5, size=positions.shape)
    return write_trajectory(positions, 1.0, box_edges(100.0, 80.0, 12.5), images=images), positions, images


def test_every_dimensionful_dataset_carries_its_h5md_unit(with_images):
    path = with_images[0]
    found = {}
    with h5py.File(path, "r") as h5file:
        h5file.visititems(lambda name, node: found.setdefault(name, node) if isinstance(node, h5py.Dataset) else None)
        for name, dataset in found.items():
            if name.endswith("/time"):
                expected = "s"
            elif name.endswith(DIMENSIONLESS):
                expected = None
            else:
                expected = UNITS[name]  # a dataset without a known unit fails here
            assert dataset.attrs.get("unit") == expected, name
            if expected is not None:
                unit_id = dataset.attrs.get_id("unit")
                assert unit_id.get_type().get_cset() == h5py.h5t.CSET_ASCII
                assert unit_id.get_space().get_simple_extent_type() == h5py.h5s.SCALAR
                assert all(UNIT_FACTOR.fullmatch(factor) for factor in expected.split(" ")), expected
        module = h5file["h5md/modules/units"]
        assert module.attrs["version"].tolist() == [1, 0] and module.attrs["system"] == "SI"


def test_image_has_positions_step_and_time_as_hard_links(with_images):
    with h5py.File(with_images[0], "r") as h5file:
        ring = h5file["particles/ring"]
        assert ring["image/step"] == ring["position/step"] and ring["image/time"] == ring["position/time"]
        assert ring["image/value"].shape == (N_FRAMES, N_PARTICLES, 3) and ring["image/value"].fletcher32


def test_unwrapped_positions_are_position_plus_image_counts_of_the_edge_vectors(with_images):
    path, positions, images = with_images
    frame = Trajectory(path)[2]
    np.testing.assert_array_equal(frame.images_hill, images[2])
    a_x, a_y, a_z = images[2].T
    expected = positions[2] + np.stack([100.0 * a_x, -12.5 * a_x + 80.0 * a_y, 200.0 * a_z], axis=1)
    np.testing.assert_allclose(frame.unwrapped_positions_hill, expected, rtol=0, atol=1e-12)
    assert h5md.recorded_images(path, 20).tolist() == images[2].tolist()
    assert h5md.recorded_images(path, 25) is None


def old_layout(write_trajectory):
    """A file as ringlmp wrote it before images and length units: no image, no units module, no unit on m."""
    path = write_trajectory(np.zeros((2, N_PARTICLES, 3)), 1.0, box_edges(100.0, 80.0))
    with h5py.File(path, "a") as h5file:
        del h5file["h5md/modules"]
        for name in ("position/value", "box/edges/value"):
            del h5file[f"particles/ring/{name}"].attrs["unit"]
    return path


def test_an_old_file_without_image_reads_and_keeps_its_layout_when_appended_to(write_trajectory):
    path = old_layout(write_trajectory)
    trajectory = Trajectory(path)
    assert trajectory.n_frames == 2 and not trajectory.has_image and trajectory[1].images_hill is None
    with pytest.raises(TrajectoryError, match="no image counts"):
        trajectory[1].unwrapped_positions_hill
    fields = {"position": np.zeros((N_PARTICLES, 3)), "velocity": np.zeros((N_PARTICLES, 3)),
              "angular_velocity": np.zeros((N_PARTICLES, 3)), "id": np.arange(1, N_PARTICLES + 1),
              "image": np.zeros((N_PARTICLES, 3), int), "box/edges": box_edges(100.0, 80.0)}
    h5md.append_frame(path, 20, 200.0, fields, {})
    with h5py.File(path, "r") as h5file:
        assert "particles/ring/image" not in h5file and h5md.published_frames(h5file) == 3
    assert h5md.damaged_frames(path) == {} and h5md.recorded_images(path, 20) is None


def test_a_damaged_image_chunk_is_named_and_never_used(with_images):
    path = with_images[0]
    with h5py.File(path, "r") as h5file:
        info = h5file["particles/ring/image/value"].id.get_chunk_info_by_coord((1, 0, 0))
    data = bytearray(path.read_bytes())
    data[info.byte_offset + 8: info.byte_offset + 64] = bytes(56)
    path.write_bytes(bytes(data))
    assert h5md.damaged_frames(path) == {1: "frame 1 (step 10): /particles/ring/image/value"}
    with pytest.raises(TrajectoryError, match=r"frame 1 \(step 10\).*'/particles/ring/image/value'"):
        Trajectory(path)[1]
    assert Trajectory(path)[2].images_hill is not None


@pytest.mark.parametrize("images", [True, False])
def test_rebuild_copies_the_image_counts_or_keeps_a_file_without_them(with_images, write_trajectory, images):
    path = with_images[0] if images else old_layout(write_trajectory)
    with h5py.File(path, "r") as h5file:
        stored = {name: np.asarray(h5file[f"particles/ring/{name}/value"]) for name in ("position", "image")
                  if f"particles/ring/{name}" in h5file}
    report = h5md.rebuild(path, 10, np.ones(N_PARTICLES), np.ones(N_PARTICLES), {}, "")
    assert report.frames == 2
    with h5py.File(path, "r") as h5file:
        ring = h5file["particles/ring"]
        assert ("image" in ring) == images
        for name, values in stored.items():
            np.testing.assert_array_equal(ring[f"{name}/value"], values[:2])
        if images:
            assert ring["image/step"] == ring["position/step"]


def test_the_last_frame_alone_is_the_trajectory_s_last_frame(with_images, tmp_path):
    path, positions, images = with_images
    h5md.mark_recomputed(path, 10, 20, 0)
    target = tmp_path / "last_frame.h5"
    assert h5md.last_frame(path, target) == 10 * (N_FRAMES - 1)
    whole, alone = Trajectory(path), Trajectory(target)
    assert len(alone) == 1 and alone.steps.tolist() == [whole.steps[-1]] and alone.times[0] == whole.times[-1]
    last, only = whole[N_FRAMES - 1], alone[0]
    np.testing.assert_array_equal(only.positions_hill, positions[-1])
    np.testing.assert_array_equal(only.images_hill, images[-1])
    for name in ("velocities_hill", "box_edges_hill"):
        np.testing.assert_array_equal(getattr(only, name), getattr(last, name))
    np.testing.assert_array_equal(alone.radius, whole.radius)
    assert alone.omega_orbit == whole.omega_orbit
    for name in h5md.OBSERVABLES:
        np.testing.assert_array_equal(alone.observable(name), whole.observable(name)[-1:])
    with h5py.File(target, "r") as h5file:
        assert h5file["particles/ring"].attrs[h5md.RECOMPUTED].tolist() == [[10, 20, 0]]
    with pytest.raises(FileExistsError):
        h5md.last_frame(path, target)  # never over a file
