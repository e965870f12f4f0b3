"""Excitation and ride: track spectra and profiles, exact first-order-hold time integration,
ride indices (RMS, Sperling, ISO 8041 weightings, EN 12299) and ride over speed."""
