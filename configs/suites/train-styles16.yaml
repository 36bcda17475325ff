# New towns of the four training styles (seeds no dataset in docs/results.md or
# docs/notebook/ was collected in) in the test weathers, with the `test`
# suite's traffic, one route per pair (16). Beside `test` (held-out styles in
# the same weathers) it tells a new layout from a new kind of town.
name: train-styles16
towns: [grid:201, village:202, suburb:203, roundabout:204]
weathers: [SoftRainSunset, WetSunset, CloudyNoon, MidRainSunset]
routes_per_pair: 1
route_length_m: [500, 2000]
seed: 200
vehicles: 40
walkers: 60
jaywalkers: 0.1
parked_per_km: 2
