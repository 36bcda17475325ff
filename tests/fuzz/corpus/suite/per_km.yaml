towns: [Metro]
weathers: [CloudyNoon]
vehicles_per_lane_km: 6.4
walkers_per_lane_km: 6.4
