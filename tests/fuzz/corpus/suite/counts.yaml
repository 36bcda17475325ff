name: counts
towns: [Harbor, grid:7]
weathers: [ClearNoon, WetSunset]
routes_per_pair: 2
route_length_m: [300, 900]
seed: 5
vehicles: 10
walkers: 12
jaywalkers: 0.1
parked_per_km: 1
max_seconds: 90
