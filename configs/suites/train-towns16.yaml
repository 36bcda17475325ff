# The training towns and weathers with the `test` suite's traffic, one route
# per pair (16): the scenes a learner trained on `--towns train --weathers
# train` has seen, with `test`'s vehicles, walkers and parked cars.
name: train-towns16
towns: [Harbor, Maple, Bayview, Ringwood]
weathers: [ClearNoon, WetNoon, HardRainNoon, ClearSunset]
routes_per_pair: 1
route_length_m: [500, 2000]
seed: 100
vehicles: 40
walkers: 60
jaywalkers: 0.1
parked_per_km: 2
