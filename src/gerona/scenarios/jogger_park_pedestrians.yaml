# generated from jogger_park_loop.yaml: the same park with pedestrians
name: jogger_park_pedestrians
description: The park loop of jogger_park_loop with five pedestrians crossing and walking along the path (thesis
  Fig. 5.12); HBZ-TT + local planner
robot: {preset: summit_xl, controller_icr: grass}
terrain: {name: grass, roughness: 0.03}
path:
  points:
  - [0, 0]
  - [20, 0]
  - [23, 1.8]
  - [27, 1.8]
  - [30, 0]
  - [45, 0]
  - [50, 5]
  - [50, 20]
  - [45, 25]
  - [30, 25]
  - [27, 27]
  - [22, 27]
  - [19, 25]
  - [5, 25]
  - [0, 20]
  - [0, 5]
  - [0, 0]
controller: kinematic_hbz_tt
speed: 2.9
target:
  loop: true
  legs:
  - {speed_mps: 1.4, duration_s: 10}
  - {speed_mps: 2.5, distance_m: 120}
  - {speed_mps: 0.0, duration_s: 5}
  - {speed_mps: 2.2, distance_m: 150}
  - {speed_mps: 1.2, distance_m: 30}
  - {speed_mps: 0.0, duration_s: 5}
  detector: {noise_std_m: 0.05, range_m: 12.0, fov_deg: 270, miss_probability: 0.05, rate_hz: 10}
following: {desired_distance_m: 2.0}
obstacles:
- {type: circle, x: 25.0, y: 0.2, radius: 0.6}
- {type: box, x: 24.5, y: 25.4, length: 2.0, width: 0.7}
- {type: circle, x: 48.6, y: 1.4, radius: 0.35}
- {type: circle, x: 48.4, y: 23.6, radius: 0.35}
- {type: circle, x: 1.5, y: 23.6, radius: 0.35}
- {type: circle, x: 12.0, y: 1.3, radius: 0.3}
- {type: box, x: 38.0, y: -1.4, length: 1.5, width: 0.6}
- {type: circle, x: 51.4, y: 12.0, radius: 0.4}
- type: circle
  radius: 0.3
  motion:
    type: waypoints
    points:
    - [14, -5]
    - [14, 5]
    speed_mps: 1.2
    loop: true
- type: circle
  radius: 0.3
  motion:
    type: waypoints
    points:
    - [53, 15]
    - [43, 15]
    speed_mps: 1.0
    loop: true
- type: circle
  radius: 0.3
  motion:
    type: waypoints
    points:
    - [36, 29]
    - [36, 21]
    speed_mps: 1.4
    loop: true
- type: circle
  radius: 0.3
  motion:
    type: waypoints
    points:
    - [-4, 12]
    - [4, 12]
    speed_mps: 1.1
    loop: true
- type: circle
  radius: 0.3
  motion:
    type: waypoints
    points:
    - [10, 26.3]
    - [40, 26.3]
    speed_mps: 1.0
    loop: true
sensors:
  lidar: {range_max_m: 12.0, fov_deg: 270, resolution_deg: 1.0, noise_std_m: 0.01, rate_hz: 10}
local_planner: {name: astar_restructured, k_o: 0.3}
collision_avoider: {}
sim: {duration_s: 160}
seed: 0
