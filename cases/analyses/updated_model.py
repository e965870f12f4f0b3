"""What a model update changes downstream: the carbody modes, the mount design and the ride of
the updated vehicle against the starting one (``updated_model.json`` of a modal-test
calibration).

Both vehicles are loaded as their files ask (their own ``[carbody.modes]``: the vertical model
the vehicle runs on), the mounts of the first equipment unit designed by the closed forms
(:func:`carbody.analyses.mount_design.design_mounts`) and the ride computed at the vehicle's
``[paper] speed_kmh`` (FRA 5 track, 60 s, seed 1; the file's mounts and the designed ones).
"""

from __future__ import annotations

from pathlib import Path

from carbody.conventions import FORMAT_VERSION

RIDE_TRACK, RIDE_SECONDS, RIDE_SEED = "fra5", 60.0, 1


def downstream(path) -> dict:
    """The carbody modes [Hz], the mount designs and the ride at speed of the vehicle file
    ``path`` (JSON data)."""
    from carbody.analyses import ride
    from carbody.analyses.mount_design import design_mounts
    from carbody.build.vehicle_file import load_vehicle

    case = load_vehicle(Path(path))
    v = case.vehicle
    out = {
        "carbody_modes_hz": dict(zip(v.carbody.modes.labels, map(float, v.carbody.modes.f_hz), strict=True)),
        "mount_design": None,
        "ride_at_speed": None,
    }
    if v.equipment:
        rows = design_mounts(case).designs
        keep = ("k_per_mount_n_per_m", "c_per_mount_ns_per_m", "kb_per_mount_n_per_m", "carbody_centre_peak")
        out["mount_design"] = {r["scheme"]: {k: _num(r[k]) for k in keep if k in r} for r in rows}
    speed = getattr(case.spec.paper, "speed_kmh", None) if case.spec.paper is not None else None
    if speed is not None:
        sweep = ride.run(
            case,
            [speed],
            track=RIDE_TRACK,
            duration=RIDE_SECONDS,
            seed=RIDE_SEED,
            designs=bool(v.equipment),
            progress=False,
        )
        out["ride_at_speed"] = {
            "speed_kmh": float(speed),
            "output": "carbody_centre",
            **{
                s: {
                    "rms_m_s2": float(sweep.get(s, "rms", "carbody_centre")[0]),
                    "sperling": float(sweep.get(s, "sperling", "carbody_centre")[0]),
                }
                for s in sweep.schemes
            },
        }
    return out


def _num(x):
    return None if x is None else float(x)


def compare(start_path, updated_path, updated_name="vehicle.toml") -> dict:
    """``updated_model.json``: :func:`downstream` of the starting and the updated vehicle
    (``updated_name``: what the updated file is called where the user finds it)."""
    return {
        "format_version": FORMAT_VERSION,
        "start": {"vehicle": str(start_path), **downstream(start_path)},
        "updated": {"vehicle": updated_name, **downstream(updated_path)},
        "ride_settings": {"track": RIDE_TRACK, "duration_s": RIDE_SECONDS, "seed": RIDE_SEED},
    }


def report(data: dict) -> list[str]:
    """Markdown lines: the updated model against the start."""
    a, b = data["start"], data["updated"]
    lines = [
        "",
        "## The updated model against the start",
        "",
        "| quantity | start | updated | change |",
        "|---|---|---|---|",
    ]

    def row(name, x, y, fmt="{:.4g}"):
        change = "–" if not (x and y) else f"{100 * (y / x - 1):+.2f} %"
        lines.append(f"| {name} | {fmt.format(x)} | {fmt.format(y)} | {change} |")

    for lab, f in a["carbody_modes_hz"].items():
        if lab in b["carbody_modes_hz"]:
            row(f"carbody {lab} [Hz]", f, b["carbody_modes_hz"][lab], "{:.4f}")
    for scheme, d in (a["mount_design"] or {}).items():
        for key, unit in (("k_per_mount_n_per_m", "N/m"), ("c_per_mount_ns_per_m", "N·s/m")):
            if key in d and d[key] is not None and scheme != "original":
                row(
                    f"{scheme} mount {key.split('_')[0]} per mount [{unit}]",
                    d[key],
                    b["mount_design"][scheme][key],
                )
    r0, r1 = a["ride_at_speed"], b["ride_at_speed"]
    if r0 is not None:
        for scheme in (s for s in r0 if isinstance(r0[s], dict)):
            row(
                f"ride at {r0['speed_kmh']:g} km/h, {scheme}: RMS [m/s²]",
                r0[scheme]["rms_m_s2"],
                r1[scheme]["rms_m_s2"],
            )
            row(
                f"ride at {r0['speed_kmh']:g} km/h, {scheme}: Sperling",
                r0[scheme]["sperling"],
                r1[scheme]["sperling"],
                "{:.3f}",
            )
    else:
        lines.append("| ride | – | – | the vehicle file gives no [paper] speed_kmh |")
    lines.append(
        f"\nBoth vehicles on their own [carbody.modes]; mounts by the closed forms; ride on the "
        f"{data['ride_settings']['track']} track, {data['ride_settings']['duration_s']:g} s, seed {data['ride_settings']['seed']}."
    )
    return lines
