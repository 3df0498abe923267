"""The snapshot figure: a title line saying what was run, an overhead view coloured by peculiar speed (or height), a
surface-density panel, and an equal-aspect edge-on view. Used by `ringlmp run` (snapshot.png), `ringlmp analyze`
and `ringlmp movie`; its panels (draw_overhead, draw_surface_density, draw_edge_on) draw on any given Axes, the
whole figure (draw_snapshot, draw_trajectory_frame) into any given Figure or SubFigure, and the plot_* wrappers
write PNGs.

Axes: Hill frame, x radial (horizontal), y orbital (vertical in the overhead views), z up; lengths in m. Particles
are drawn as circles of their true radius in data units on equal-aspect axes, so a sphere looks round in every
panel and the edge-on panel shows the layer's true thickness against the patch width.
"""
from __future__ import annotations

import math
import tomllib

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import EllipseCollection
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from ringlmp.physics.hill import peculiar_speed
from ringlmp.physics.lattice import ShearLattice

FIGURE_WIDTH = 11.0  # inches
MIN_EDGE_HEIGHT = 0.7  # inches: the edge-on panel of a very thin layer stays readable
LABELS_BESIDE = 1.0  # inches beside a panel for its y tick labels and label
OVERHEAD_BELOW = 1.4  # inches above and below an overhead panel: its title, x labels, colour bar and its label
EDGE_BELOW = 0.8  # inches above and below the edge-on panel: its title and x labels
TITLE_HEIGHT = 0.4  # inches: the title line
DENSITY_CELL_RADII = 3.0  # surface-density cells of ~3 radii (~3 particles each at tau ~ 1) ...
DENSITY_SMOOTHING_CELLS = 1.5  # ... smoothed by a Gaussian of 1.5 cells: ~5 radii, Poisson noise ~20 %


def run_metadata(parameters: dict) -> dict:
    """What a snapshot's title says about a run, from a trajectory's /parameters (its config_toml and attrs):
    tau_dyn, density [kg m-3], cohesion model and strength c [Pa], softening, toomre_wavelength [m], omega_orbit
    [s-1]; keys the file lacks are left out (a converted dump may have no config)."""
    meta = {}
    text = parameters.get("config_toml", "")
    if isinstance(text, bytes):
        text = text.decode()
    try:
        config = tomllib.loads(text) if text else {}
    except tomllib.TOMLDecodeError:
        config = {}
    patch, particles = config.get("patch", {}), config.get("particles", {})
    cohesion, contact = config.get("cohesion", {}), config.get("contact", {})
    for key, section, name in (("tau_dyn", patch, "tau_dyn"), ("density", particles, "density"),
                               ("softening", contact, "softening"), ("cohesion_model", cohesion, "model"),
                               ("cohesion", cohesion, "strength")):
        if name in section:
            meta[key] = section[name]
    for key in ("toomre_wavelength", "omega_orbit"):
        if key in parameters:
            meta[key] = float(parameters[key])
    return meta


def _orbits_text(orbits: float) -> str:
    """Orbits to two decimals, or two significant figures below 0.1 (a short test run is not "t = 0.00")."""
    return f"{orbits:.2f}" if orbits >= 0.095 or orbits == 0 else f"{orbits:.2g}"


def snapshot_title(metadata: dict, time: float | None, n_particles: int) -> str:
    """One line: time in orbits, tau_dyn, rho, c, N, softening (the parts `metadata` has; see run_metadata)."""
    parts = []
    omega = metadata.get("omega_orbit")
    if time is not None and omega:
        parts.append(f"t = {_orbits_text(time * omega / (2 * math.pi))} orbits")
    if "tau_dyn" in metadata:
        parts.append(f"τ_dyn = {metadata['tau_dyn']:g}")
    if "density" in metadata:
        parts.append(f"ρ = {metadata['density']:g} kg m⁻³")
    if "cohesion_model" in metadata:
        model = metadata["cohesion_model"]
        parts.append("c = 0 (no cohesion)" if model == "none" else f"c = {metadata.get('cohesion', 0):g} Pa ({model})")
    parts.append(f"N = {n_particles}")
    if "softening" in metadata:
        parts.append(f"softening {metadata['softening']:g}")
    return "   ".join(parts)


def surface_density(positions_hill, masses, lattice: ShearLattice, cell: float, smoothing: float = 0.0):
    """(Sigma (n_x, n_y) kg m-2 -- or particles m-2 if masses is None --, extent [x0, x1, y0, y1] m) on square-ish
    cells of about `cell` metres over the patch rectangle, optionally smoothed by a Gaussian of `smoothing` cells.
    The smoothing sees the sheared periodic neighbours (the grid is extended by 4 sigma with the particles' images,
    smoothed, and cut back), so a wake crossing the radial boundary continues at its shifted azimuth."""
    x, y, _ = lattice.wrap(positions_hill[:, 0], positions_hill[:, 1])
    half_x, half_y = 0.5 * lattice.length_radial, 0.5 * lattice.length_azimuthal
    n_x = max(4, int(round(lattice.length_radial / cell)))
    n_y = max(4, int(round(lattice.length_azimuthal / cell)))
    h_x, h_y = lattice.length_radial / n_x, lattice.length_azimuthal / n_y
    weights = np.ones_like(x) if masses is None else np.broadcast_to(masses, x.shape)
    pad = int(np.ceil(4 * smoothing)) if smoothing > 0 else 0
    if pad:
        x, y, source = lattice.images(x, y, pad * h_x, pad * h_y)
        weights = weights[source]
    counts, _, _ = np.histogram2d(x, y, bins=(n_x + 2 * pad, n_y + 2 * pad), weights=weights,
                                  range=[[-half_x - pad * h_x, half_x + pad * h_x],
                                         [-half_y - pad * h_y, half_y + pad * h_y]])
    if pad:
        from scipy.ndimage import gaussian_filter
        counts = gaussian_filter(counts, smoothing, mode="constant", truncate=4.0)[pad:-pad, pad:-pad]
    return counts / (h_x * h_y), [-half_x, half_x, -half_y, half_y]


def discs(axes, centres, radii, colors=None, cmap="viridis", norm=None):
    """Particles as true-size circles [data units] on `axes`, in the given order (later ones on top); returns the
    collection (for colour bars). colors: (N,) values mapped through cmap and norm (a Normalize; None: their range),
    or None for dark grey."""
    diameters = 2 * np.broadcast_to(radii, (len(centres),))
    collection = EllipseCollection(diameters, diameters, np.zeros(len(centres)), units="xy", offsets=centres,
                                   offset_transform=axes.transData, linewidths=0)
    if colors is None:
        collection.set_facecolor("0.2")
    else:
        collection.set_array(np.asarray(colors))
        collection.set_cmap(cmap)
        if norm is not None:
            collection.set_norm(norm)
    axes.add_collection(collection)
    return collection


def _ordered(order, positions_hill, radii, colors):
    """Particles re-ordered for drawing (the last drawn shows on top)."""
    radii = np.broadcast_to(radii, (len(positions_hill),))[order]
    return positions_hill[order], radii, None if colors is None else np.asarray(colors)[order]


def draw_overhead(ax, positions_hill, radii, box_edges, colors=None, cmap="viridis", norm=None):
    """The patch seen from above on `ax`: x radial across, y orbital up [m], equal aspect, the highest particles
    drawn last (as a viewer above the ring sees them); returns ax. radii (N,) or scalar [m]; box_edges (3, 3) Hill
    lattice rows [m]; colors, cmap, norm as for discs."""
    lattice = ShearLattice.from_edges(box_edges)
    positions, radii, colors = _ordered(np.argsort(positions_hill[:, 2]), positions_hill, radii, colors)
    discs(ax, positions[:, :2], radii, colors, cmap, norm)
    ax.set(xlim=(-0.5 * lattice.length_radial, 0.5 * lattice.length_radial), xlabel="x (radial) [m]",
           ylim=(-0.5 * lattice.length_azimuthal, 0.5 * lattice.length_azimuthal), ylabel="y (orbital) [m]",
           aspect="equal")
    return ax


def draw_edge_on(ax, positions_hill, radii, box_edges, colors=None, cmap="viridis", norm=None, z_extent=None):
    """The patch seen edge-on from -y on `ax`: x radial across, z up [m], equal aspect (the layer's true thickness
    against the patch width), z from -z_extent to z_extent [m] (default: the highest particle's top), the nearest
    particles drawn last; returns ax. Other arguments as draw_overhead."""
    lattice = ShearLattice.from_edges(box_edges)
    if z_extent is None:
        z_extent = max(float(np.abs(positions_hill[:, 2]).max() + np.max(radii)), 1e-9)
    positions, radii, colors = _ordered(np.argsort(-positions_hill[:, 1]), positions_hill, radii, colors)
    discs(ax, positions[:, [0, 2]], radii, colors, cmap, norm)
    ax.set(xlim=(-0.5 * lattice.length_radial, 0.5 * lattice.length_radial), xlabel="x (radial) [m]",
           ylim=(-z_extent, z_extent), ylabel="z [m]", aspect="equal")
    return ax


def draw_surface_density(ax, positions_hill, radii, box_edges, masses=None):
    """The surface density seen from above on `ax` (x radial across, y orbital up [m]): kg m-2 if masses (N,) [kg]
    are given, else particles per m2, on cells of DENSITY_CELL_RADII largest radii smoothed over
    DENSITY_SMOOTHING_CELLS cells (surface_density), grey levels; returns ax (its image: ax.images[0])."""
    lattice = ShearLattice.from_edges(box_edges)
    sigma, extent = surface_density(positions_hill, masses, lattice, smoothing=DENSITY_SMOOTHING_CELLS,
                                    cell=max(DENSITY_CELL_RADII * float(np.max(radii)), lattice.length_radial / 128))
    ax.imshow(sigma.T, origin="lower", extent=extent, cmap="Greys", aspect="equal", interpolation="bilinear")
    ax.set(xlabel="x (radial) [m]", ylabel="y (orbital) [m]")
    return ax


def draw_snapshot(figure, positions_hill, radii, box_edges, colors=None, color_label=None, cmap="viridis",
                  title=None, *, velocities_hill=None, omega_orbit=None, masses=None, z_extent=None,
                  clim=None):
    """Draw the snapshot panels into an empty `figure` (a Figure or SubFigure); returns it. z_extent [m] and clim
    (colour range) fix the scales (a movie keeps them over its frames); other arguments as plot_snapshot."""
    lattice = ShearLattice.from_edges(box_edges)
    if z_extent is None:
        z_extent = max(float(np.abs(positions_hill[:, 2]).max() + np.max(radii)), 1e-9)
    if colors is None and velocities_hill is not None and omega_orbit is not None:
        colors = 1e3 * peculiar_speed(positions_hill, velocities_hill, omega_orbit)
        color_label, cmap = "peculiar speed |v − v_shear| [mm s⁻¹]", "inferno"
    elif colors is None:
        colors, color_label, cmap = positions_hill[:, 2], "height z [m]", "coolwarm"
    norm = Normalize(*(clim if clim is not None else np.percentile(colors, [1, 99])))
    grid = figure.add_gridspec(2, 2, height_ratios=_row_heights(lattice, z_extent))
    top, density = figure.add_subplot(grid[0, 0]), figure.add_subplot(grid[0, 1])
    edge = figure.add_subplot(grid[1, :])
    draw_overhead(top, positions_hill, radii, box_edges, colors, cmap, norm).set_title("overhead")
    figure.colorbar(top.collections[0], ax=top, label=color_label or "", shrink=0.8, location="bottom")
    draw_surface_density(density, positions_hill, radii, box_edges, masses).set_title(
        f"surface density (smoothed over ~{DENSITY_CELL_RADII * DENSITY_SMOOTHING_CELLS:.1f} R)")
    figure.colorbar(density.images[0], ax=density, shrink=0.8, location="bottom",
                    label="Σ [kg m⁻²]" if masses is not None else "particles per m²")
    draw_edge_on(edge, positions_hill, radii, box_edges, colors, cmap, norm, z_extent).set_title(
        "edge-on (equal aspect)")
    if title:
        figure.suptitle(title, fontsize="medium")
    return figure


def _row_heights(lattice: ShearLattice, z_extent: float) -> tuple[float, float]:
    """Inches of the snapshot's two rows at FIGURE_WIDTH: the overhead panels (each half the width, at the patch's
    aspect) with their titles, labels and colour bars, and the equal-aspect edge-on panel (z in +-z_extent [m])."""
    overhead = (0.5 * FIGURE_WIDTH - LABELS_BESIDE) * lattice.length_azimuthal / lattice.length_radial
    edge = max(MIN_EDGE_HEIGHT, (FIGURE_WIDTH - LABELS_BESIDE) * 2 * z_extent / lattice.length_radial)
    return overhead + OVERHEAD_BELOW, edge + EDGE_BELOW


def figure_size(box_edges, z_extent: float) -> tuple[float, float]:
    """Inches (width, height) of a snapshot figure for a patch whose particles reach z_extent [m] (_row_heights and
    the title line)."""
    return FIGURE_WIDTH, sum(_row_heights(ShearLattice.from_edges(box_edges), z_extent)) + TITLE_HEIGHT


def _save(figure, path, dpi):
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=dpi)


def _snapshot_figure(positions_hill, radii, box_edges) -> Figure:
    """An empty figure sized for the snapshot of these particles (figure_size)."""
    z_extent = max(float(np.abs(positions_hill[:, 2]).max() + np.max(radii)), 1e-9)
    return Figure(figsize=figure_size(box_edges, z_extent), layout="constrained")


def plot_snapshot(positions_hill, radii, box_edges, path, colors=None, color_label=None, cmap="viridis",
                  title=None, *, velocities_hill=None, omega_orbit=None, masses=None, dpi=120):
    """Snapshot of one frame (paper Fig. 3 style) written to `path` (PNG): overhead view, surface density, edge-on
    view, title line (draw_snapshot draws it into a given figure).

    positions_hill (N, 3) [m]; radii (N,) or scalar [m]; box_edges (3, 3) Hill lattice rows [m].
    Colour: per-particle `colors` with `color_label` and `cmap`; else the peculiar speed if velocities_hill
    (N, 3) [m s-1] and omega_orbit [s-1] are given; else the height z. masses (N,) [kg] make the density panel
    Sigma in kg m-2 (else particles per m2). title: the line above the panels (see snapshot_title).
    """
    figure = draw_snapshot(_snapshot_figure(positions_hill, radii, box_edges), positions_hill, radii, box_edges,
                           colors, color_label, cmap, title, velocities_hill=velocities_hill,
                           omega_orbit=omega_orbit, masses=masses)
    _save(figure, path, dpi)


def draw_trajectory_frame(figure, trajectory, frame, **options):
    """draw_snapshot of a Trajectory frame into `figure` with everything the file knows: speed colours, masses, the
    title line from /parameters (config_toml); returns the figure."""
    metadata = run_metadata({"omega_orbit": trajectory.omega_orbit, **trajectory.parameters})
    return draw_snapshot(figure, frame.positions_hill, trajectory.radius, frame.box_edges_hill,
                         title=snapshot_title(metadata, frame.time, trajectory.n_particles),
                         velocities_hill=frame.velocities_hill, omega_orbit=trajectory.omega_orbit,
                         masses=trajectory.mass if trajectory.has_mass else None, **options)


def plot_trajectory_frame(trajectory, frame, path, dpi=120, **options) -> None:
    """draw_trajectory_frame written to `path` (PNG): the driver's snapshot.png."""
    figure = _snapshot_figure(frame.positions_hill, trajectory.radius, frame.box_edges_hill)
    _save(draw_trajectory_frame(figure, trajectory, frame, **options), path, dpi)
