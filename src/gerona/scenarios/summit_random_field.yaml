name: summit_random_field
description: Summit XL at 2 m/s on a 40 m straight path through six boxes near the path (the bench's random fields put their own boxes)
robot: {preset: summit_xl, controller_icr: grass}
terrain: {name: grass, roughness: 0.03}
path: {generator: straight, params: {length_m: 40.0}}
controller: kinematic_hbz
speed: 2.0
obstacles:
  - {type: box, x: 10.0, y: 0.4, length: 0.8, width: 0.8}
  - {type: box, x: 17.0, y: -0.6, length: 0.6, width: 0.6}
  - {type: box, x: 24.0, y: 0.9, length: 1.0, width: 1.0}
  - {type: box, x: 29.0, y: -0.2, length: 0.7, width: 0.7}
  - {type: box, x: 33.0, y: 1.3, length: 0.5, width: 0.5}
  - {type: box, x: 20.0, y: 1.8, length: 0.9, width: 0.9}
sensors:
  lidar: {range_max_m: 12.0, fov_deg: 270, resolution_deg: 1.0, noise_std_m: 0.01, rate_hz: 10}
local_planner: {name: astar_restructured, k_o: 0.3}
collision_avoider: {}
sim: {duration_s: 90}
seed: 0
