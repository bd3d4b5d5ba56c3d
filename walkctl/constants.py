"""Physical constants shared by the simulator and the controller (each defined once)."""

#: Standard gravity [m/s^2]; the simulator's and every model's (LIPM, WBC regulator).
GRAVITY = 9.81
