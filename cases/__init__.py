"""Vehicle cases (TOML with provenance), the paper reproduction, reports and the CLI."""

from cases.build.vehicle_file import VehicleCase, load_vehicle, shipped_cases

__all__ = ["VehicleCase", "load_vehicle", "shipped_cases"]
