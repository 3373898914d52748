name: summit_avoidance_oval
description: Summit XL at 2.5 m/s on the 99.15 m oval driven three times with three boxes on the path, local planner + HBZ (thesis §5.7.1, Fig. 5.10)
robot: {preset: summit_xl, controller_icr: grass}
terrain: {name: grass, roughness: 0.03}
path: {generator: oval, params: {straight_m: 30.7, radius_m: 6.0, laps: 3}}
controller: kinematic_hbz
speed: 2.5
obstacles:
  - {type: box, x: 15.0, y: 0.0, length: 0.8, width: 0.8}
  - {type: box, x: 22.0, y: 12.0, length: 0.8, width: 0.8}
  - {type: box, x: 6.0, y: 12.0, length: 0.8, width: 0.8}
sensors:
  lidar: {range_max_m: 12.0, fov_deg: 270, resolution_deg: 1.0, noise_std_m: 0.01, rate_hz: 10}
local_planner: {name: astar_restructured, k_o: 0.3}
collision_avoider: {}
sim: {duration_s: 600}
seed: 0
