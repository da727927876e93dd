"""Named world profiles: the noise levels and obstacle densities of the robustness protocol.

One table for the evaluation's cells, the training's randomisation, its validation and the
demo, so a name means the same world everywhere. numpy-free, ROS-free.
"""

from __future__ import annotations

from dataclasses import replace

from sim_world.params import WorldParams

NOISE_PROFILES: dict[
    str, tuple[float, float]
] = {  # name -> (process-noise scale, lidar sigma [m])
    "noiseless": (0.0, 0.0),
    "low": (0.25, 0.05),
    "paper": (1.0, 0.2),
}
DENSITIES: dict[
    str, tuple[int, int]
] = {  # name -> obstacles per episode (min, max) in the 14 x 14 m square
    "paper": (1, 5),
    "dense": (6, 10),
}


def with_profile(
    params: WorldParams,
    noise: str | None = None,
    density: str | None = None,
    n_followers: int | None = None,
) -> WorldParams:
    """``params`` with a named noise level, obstacle density and (evenly spaced) follower count."""
    changes: dict = {}
    if noise is not None:
        if noise not in NOISE_PROFILES:
            raise ValueError(
                f"noise profile must be one of {', '.join(NOISE_PROFILES)}, got '{noise}'"
            )
        changes["noise_scale"], changes["lidar_noise_std_m"] = NOISE_PROFILES[noise]
    if density is not None:
        if density not in DENSITIES:
            raise ValueError(
                f"obstacle density must be one of {', '.join(DENSITIES)}, got '{density}'"
            )
        changes["obstacles_min"], changes["obstacles_max"] = DENSITIES[density]
    if n_followers is not None and n_followers != params.n_followers:
        changes["n_followers"], changes["slot_angles_deg"] = n_followers, ()
    return replace(params, **changes)


def parse_cell(cell: str) -> tuple[str, str, int | None]:
    """'noise/density' or 'noise/density/followers' -> (noise, density, followers or None)."""
    parts = cell.split("/")
    if len(parts) not in (2, 3) or parts[0] not in NOISE_PROFILES or parts[1] not in DENSITIES:
        raise ValueError(
            f"profile '{cell}' is not 'noise/density[/followers]' with noise in "
            f"{', '.join(NOISE_PROFILES)} and density in {', '.join(DENSITIES)}"
        )
    return parts[0], parts[1], int(parts[2]) if len(parts) == 3 else None


def cell_params(params: WorldParams, cell: str) -> WorldParams:
    noise, density, followers = parse_cell(cell)
    return with_profile(params, noise, density, followers)
