"""What comes in: the schema of vehicle, study and calibration files (every problem at once,
with the nearest valid name), the input errors, modal-data files made elsewhere (NPZ, UFF), and
vehicle files written back with their comments kept. Nothing here solves anything."""
