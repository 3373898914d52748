name: jogger_long_run
description: A long person-following run in the spirit of thesis Fig. 5.11 (≈ 1.8 km, v_avg ≈ 2.2 m/s) — a jogger round a 478 m campus loop on grass, macadam and a vinyl hall floor, with trees, posts and pedestrians; HBZ-TT + local planner
robot: {preset: summit_xl, controller_icr: grass}
terrain: {name: grass, roughness: 0.03}
path: {generator: rectangle_field, params: {width_m: 160.0, height_m: 60.0, corner_radius_m: 6.0}}
controller: kinematic_hbz_tt
speed: 2.9
terrain_patches:
  - {terrain: macadam, x_min: 30.0, x_max: 130.0, y_min: -5.0, y_max: 5.0}   # the road along the south side
  - {terrain: macadam, x_min: 160.0, x_max: 172.0, y_min: 0.0, y_max: 72.0}  # and the east side
  - {terrain: vinyl, x_min: 60.0, x_max: 100.0, y_min: 67.0, y_max: 77.0}    # through a hall on the north side
target:
  loop: true
  legs:
    - {speed_mps: 1.4, duration_s: 10}
    - {speed_mps: 2.4, distance_m: 450}
    - {speed_mps: 0.0, duration_s: 6}
    - {speed_mps: 2.2, distance_m: 500}
    - {speed_mps: 1.3, distance_m: 60}
    - {speed_mps: 2.5, distance_m: 500}
    - {speed_mps: 0.0, duration_s: 6}
    - {speed_mps: 2.3, distance_m: 300}
    - {speed_mps: 0.0, duration_s: 10}
  detector: {noise_std_m: 0.05, range_m: 12.0, fov_deg: 270, miss_probability: 0.05, rate_hz: 10}
following: {desired_distance_m: 2.0}
obstacles:
  - {type: circle, x: 20.0, y: 1.3, radius: 0.3}
  - {type: circle, x: 55.0, y: -1.3, radius: 0.4}
  - {type: box, x: 90.0, y: 1.5, length: 2.0, width: 0.6}
  - {type: circle, x: 140.0, y: -1.2, radius: 0.35}
  - {type: circle, x: 163.3, y: 2.7, radius: 0.35}
  - {type: circle, x: 167.4, y: 30.0, radius: 0.4}
  - {type: box, x: 164.6, y: 45.0, length: 0.6, width: 1.5}
  - {type: circle, x: 120.0, y: 73.3, radius: 0.3}
  - {type: box, x: 59.5, y: 73.6, length: 0.4, width: 1.6}   # the hall's door posts
  - {type: box, x: 59.5, y: 70.4, length: 0.4, width: 1.6}
  - {type: circle, x: 30.0, y: 70.6, radius: 0.4}
  - {type: circle, x: -7.3, y: 40.0, radius: 0.35}
  - {type: circle, x: -4.5, y: 15.0, radius: 0.3}
  # pedestrians crossing to and fro (2 s pauses); their delays keep them 1.5 m or more from the jogger
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[70, -6], [70, 6]], speed_mps: 1.2, start_delay_s: 5.0}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[172, 52], [160, 52]], speed_mps: 1.0, start_delay_s: 6.5}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[100, 66], [100, 78]], speed_mps: 1.3, start_delay_s: 5.5}}
  - {type: circle, radius: 0.3, motion: {type: crossing, points: [[-12, 30], [-2, 30]], speed_mps: 1.1}}
sensors:
  lidar: {range_max_m: 12.0, fov_deg: 270, resolution_deg: 1.0, noise_std_m: 0.01, rate_hz: 10}
local_planner: {name: astar_restructured, k_o: 0.3}
collision_avoider: {}
sim: {duration_s: 850}
seed: 0
