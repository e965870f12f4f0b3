"""What the commands compute on built vehicles: the paper reproduction and its absorber tables,
the carbody models side by side, refinement, ride over speed, mount design (one unit, or every
unit over a speed band), calibration, parameter studies and their executors, the file check."""
