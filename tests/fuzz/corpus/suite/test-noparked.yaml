# The `test` suite without its parked cars: the same held-out towns and test
# weathers, routes (seed 200, two per pair, 0.5-2 km) and traffic (40
# vehicles, 60 walkers, 10 % jaywalkers), but no car standing in the route's
# lanes. A diagnostic beside `test`, not a replacement: it measures how much
# of a learner's gap to the expert there is the parked cars.
name: test-noparked
towns: [Metro, Orbit]
weathers: [SoftRainSunset, WetSunset, CloudyNoon, MidRainSunset]
routes_per_pair: 2
route_length_m: [500, 2000]
seed: 200
vehicles: 40
walkers: 60
jaywalkers: 0.1
parked_per_km: 0
