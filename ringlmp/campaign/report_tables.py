"""report.md of `ringlmp sweep report`: one line per run in an overview table, then one table per run of its
summary.csv row, in the units ring papers use."""

from __future__ import annotations

import math
from pathlib import Path


UNITS_NOTE = ("Lengths in m and in the Toomre wavelength λ_c, speeds in ΩR, energies per mass in J kg⁻¹, "
              "viscosities in m² s⁻¹ and R²Ω; ± is the analysis' error (over frames); — marks what was not measured.")


def _number(value, digits: int = 3) -> str:
    if value is None or value == "" or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return f"{float(value):.{digits}g}"


def _percent(share) -> str:
    text = _number(share)
    return text if text == "—" else f"{100 * float(share):.0f} %"


def _with_error(value, error, digits: int = 3) -> str:
    text = _number(value, digits)
    return text if text == "—" or _number(error) == "—" else f"{text} ± {_number(error, 2)}"


def run_table(row: dict, config) -> list[str]:
    """Markdown lines of one run's table: row is its summary.csv row (report.row_for), config its Config."""
    omega_r = config.physics.omega_orbit * config.physics.reference_radius
    lambda_c = config.physics.toomre_wavelength
    lx, ly = config.physics.patch_size
    sigma = [row.get(f"sigma_{axis}_m_s") for axis in "xyz"]
    sigma_text = ", ".join(_number(None if s in (None, "") else float(s) / omega_r) for s in sigma)
    wavelength = row.get("wake_wavelength_m")
    wave_text = _number(wavelength)
    if wave_text != "—":
        wave_text += f" m ({float(wavelength) / lambda_c:.2g} λ_c), pitch {_number(row.get('wake_pitch_angle_deg'))}°"
    clump = _with_error(row.get("clump_semi_major_axis_m"), row.get("clump_semi_major_axis_err_m"))
    density = _with_error(row.get("clump_max_number_density_m2"), row.get("clump_max_number_density_err_m2"))
    spans = str(row.get("spans_patch")) == "True"
    energies = [_number(row.get(f"kinetic_energy_{part}_j_kg")) for part in ("total", "translational", "rotational")]
    aggregate = (f"{_with_error(row.get('largest_aggregate_share'), row.get('largest_aggregate_share_err'), 2)}, "
                 f"{_number(row.get('largest_aggregate_width_m'))} m × {_number(row.get('largest_aggregate_length_m'))} m")
    percolating = row.get("aggregates_percolating_frames")
    if percolating not in (None, "") and float(percolating) > 0.0:
        aggregate += f" (percolates the patch in {float(percolating):.0%} of the frames)"
    equilibrium = (f"from {_number(row.get('equilibrium_orbits'))} orbits" if str(row.get("equilibrated")) == "True"
                   else "not detected (averages over the second half)")
    if row.get("equilibrium_over") == "evolution rows":
        equilibrium += " (over the evolution rows: this machine's frames start at the resume)"
    lines = [
        f"### {row['id']}: c = {_number(config.physics.cohesion.strength)} Pa, τ_dyn {_number(config.physics.patch.tau_dyn)}, "
        f"ρ {_number(config.physics.particles.density, 4)} kg m⁻³, ε {_number(config.physics.contact.restitution_n)}, "
        f"softening {_number(config.physics.contact.softening)}",
        "",
        "| quantity | value |",
        "|---|---|",
        f"| state, orbits run | {row.get('state')}, {_number(row.get('orbits_done'))} |",
        f"| equilibrium (MSER on the kinetic energy) | {equilibrium} |",
        f"| patch | {lx:.0f} m × {ly:.0f} m ({lx / lambda_c:.2g} × {ly / lambda_c:.2g} λ_c, "
        f"λ_c = {lambda_c:.0f} m), "
        f"{config.physics.n_particles} particles |",
        f"| k_n, v_esc | {_number(config.physics.k_n)} kg s⁻², {_number(row.get('v_esc_over_omega_r'))} ΩR |",
        f"| structure (strongest wave: relative amplitude, power / Poisson) | {row.get('structure') or '—'} "
        f"(A = {_number(row.get('wake_amplitude'), 2)}, {_number(row.get('wake_strength'), 2)}; "
        f"trailing wakes in {_percent(row.get('wake_frames_share'))} of the frames) |",
        f"| largest clump: semi-major axis | {clump} m" + (" (spans the patch)" if spans else "") + " |",
        f"| max projected number density | {density} m⁻² |",
        f"| largest aggregate of touching particles: share of the particles, width × length | {aggregate} |",
        f"| shear across the largest aggregate, d v_y / d x (Keplerian −1.5, rigid 0) | "
        f"{_number(row.get('largest_aggregate_shear_omega'), 2)} Ω |",
        f"| τ_phys (photometric) | {_with_error(row.get('tau_phys'), row.get('tau_phys_err'))} |",
        f"| σ_x, σ_y, σ_z | {sigma_text} ΩR (ΩR = {omega_r * 1e3:.3g} mm s⁻¹) |",
        f"| particles faster than 5 mm s⁻¹ (peculiar; the paper's Fig. 10: none at low cohesion) | "
        f"{_number(row.get('fraction_faster_5mm_s'), 2)} |",
        f"| kinetic energy per mass: total (translational, rotational) | {energies[0]} ({energies[1]}, "
        f"{energies[2]}) J kg⁻¹ |",
        f"| wake wavelength, pitch | {wave_text} |",
        f"| ν translational, collisional, gravitational | {_number(row.get('nu_translational_m2_s'))}, "
        f"{_number(row.get('nu_collisional_m2_s'))}, {_number(row.get('nu_gravitational_m2_s'))} m² s⁻¹ |",
        f"| ν total | {_with_error(row.get('nu_total_m2_s'), row.get('nu_total_error_m2_s'))} m² s⁻¹ = "
        f"{_number(row.get('nu_total_r2_omega'))} R²Ω = "
        f"{_number(row.get('nu_total_g2_sigma2_omega3'))} G²Σ²/Ω³ |",
        f"| scale height, filling factor, Toomre Q | {_number(row.get('scale_height_m'))} m, "
        f"{_number(row.get('filling_factor'))}, {_number(row.get('toomre_q'))} |",
        f"| largest overlap, particles overlapping > 1 % | {_number(row.get('max_overlap_diameters'))} diameters, "
        f"{_number(row.get('fraction_overlap_above_1pct'))} |",
        "",
    ]
    return lines


OVERVIEW_HEADER = ("| run | c (Pa) | s | patch (λ_c) | orbits | equilibrium from (orbits) | structure (A) "
                   "| clump a (m) | max n (m⁻²) | τ_phys | σ_x, σ_y, σ_z (ΩR) | E/M (J/kg) | > 5 mm/s "
                   "| wake λ (λ_c), pitch "
                   "| ν_trans, ν_coll, ν_grav (m²/s); ν (G²Σ²/Ω³) | H (m) | Q | max overlap (d) "
                   "| largest aggregate (share; shear, Ω) |")
OVERVIEW_NOTE = ("Each run's means after equilibrium (MSER on the kinetic energy; \"none\": not reached, the "
                 "means are over the second half of its frames), ± over the frames: σ in ΩR, E/M translational "
                 "+ rotational, "
                 "\"> 5 mm/s\" the share faster than the paper's Fig. 10 threshold, structure and A the strongest "
                 "wave's label and relative amplitude, clump a and max n the paper's clump finder (⚑: it reached "
                 "its branch limit, the structure spans the patch), ν the viscosity's parts and total, H the scale "
                 "height, Q Toomre's parameter, the largest overlap in diameters, the largest aggregate of touching "
                 "particles (share of the particles; the shear across it, Keplerian −1.5, rigid 0).")


def overview_line(label: str, row: dict, omega_r: float) -> str:
    """One run's line of the overview table (OVERVIEW_HEADER): row its summary.csv row (numbers or their text),
    omega_r its speed unit Omega R [m s-1]."""
    lambda_c = float(row["toomre_wavelength_m"])
    sigma = ", ".join(_number(None if row.get(f"sigma_{axis}_m_s") in (None, "") else
                              float(row[f"sigma_{axis}_m_s"]) / omega_r) for axis in "xyz")
    wavelength = row.get("wake_wavelength_m")
    wave = "—" if _number(wavelength) == "—" else \
        f"{float(wavelength) / lambda_c:.2g}, {_number(row.get('wake_pitch_angle_deg'), 2)}°"
    spans = " ⚑" if str(row.get("spans_patch")) == "True" else ""
    viscosity = ", ".join(_number(row.get(f"nu_{part}_m2_s"), 2) for part in ("translational", "collisional",
                                                                               "gravitational"))
    aggregate = _with_error(row.get("largest_aggregate_share"), row.get("largest_aggregate_share_err"), 2)
    if aggregate != "—":
        aggregate += f"; {_number(row.get('largest_aggregate_shear_omega'), 2)}"
    structure = f"{row.get('structure') or '—'} ({_number(row.get('wake_amplitude'), 2)})"
    patch = f"{float(row['patch_radial_m']) / lambda_c:.2g} × {float(row['patch_azimuthal_m']) / lambda_c:.2g}"
    equilibrium = _number(row.get("equilibrium_orbits"), 2) if str(row.get("equilibrated")) == "True" else "none"
    cells = [label, _number(row.get("cohesion.strength")), _number(row.get("contact.softening")), patch,
             _number(row.get("orbits_done")), equilibrium, structure,
             _with_error(row.get("clump_semi_major_axis_m"), row.get("clump_semi_major_axis_err_m")) + spans,
             _with_error(row.get("clump_max_number_density_m2"), row.get("clump_max_number_density_err_m2")),
             _with_error(row.get("tau_phys"), row.get("tau_phys_err"), 2), sigma,
             _number(row.get("kinetic_energy_total_j_kg"), 2), _number(row.get("fraction_faster_5mm_s"), 2), wave,
             f"{viscosity}; {_number(row.get('nu_total_g2_sigma2_omega3'))}", _number(row.get("scale_height_m")),
             _number(row.get("toomre_q"), 2), _number(row.get("max_overlap_diameters"), 2), aggregate]
    return "| " + " | ".join(cells) + " |"


def overview_table(labelled_rows) -> list[str]:
    """Markdown lines of the overview: (label, summary.csv row, Omega R [m s-1]) per run, one line each."""
    return [OVERVIEW_HEADER, "|" + "---|" * (OVERVIEW_HEADER.count(" | ") + 1)] + \
        [overview_line(label, row, omega_r) for label, row, omega_r in labelled_rows]


def write_report_tables(rows_and_configs, path: Path, title: str, kept=()) -> Path:
    """report.md: the overview of every run, then a table per run; rows_and_configs: (summary.csv row, Config)
    pairs (a row as summary.csv holds it: numbers or their text); kept: ids of runs whose rows an earlier report
    wrote and this one keeps (no trajectory here)."""
    lines = [f"# {title}", "", UNITS_NOTE, ""]
    if kept:
        lines += [f"Kept from the earlier report in this folder (their trajectories are not on the machine that "
                  f"wrote this one; their rows, here and in summary.csv and evolution.csv, are the earlier "
                  f"report's, and they are in the figures of summary numbers, not in those drawn from frames): "
                  f"{', '.join(kept)}.", ""]
    lines += ["## All runs", "", OVERVIEW_NOTE, ""]
    lines += overview_table([(row["id"], row, config.physics.omega_orbit * config.physics.reference_radius)
                             for row, config in rows_and_configs]) + ["", "## Each run", ""]
    for row, config in rows_and_configs:
        lines.extend(run_table(row, config))
    Path(path).write_text("\n".join(lines))
    return Path(path)
