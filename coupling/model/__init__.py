"""The vehicle model: descriptions (carbody, bogies, suspensions, equipment, mounts), assembly
into M, C, K with the time-lagged wheelset inputs, first-order form, damped modes, frequency
responses and the geometric filtering of the wheelbase and bogie spacing."""
