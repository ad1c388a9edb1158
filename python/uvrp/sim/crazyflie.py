"""Crazyflie 2.1 parameters in one place (SI units)."""

#: Body radius used for collision checks: 46 mm arm plus propeller tip, rounded up.
RADIUS_M = 0.05
MASS_KG = 0.027
#: Below this distance between drones that do not fly in one group, the simulator counts a
#: collision (propeller wash makes closer passes unsafe).
SAFETY_DISTANCE_M = 0.15
#: Flight altitude of every leg (the plan is two-dimensional).
ALTITUDE_M = 0.5
