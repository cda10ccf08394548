name: paper_disturbances
description: nominal + each family of the paper's list at mild, hard, severe levels
  + a combination
include: []
levels: []
scenarios:
- name: flat
  level: nominal
  description: 'no disturbance: the reference walk'
  episodes: 6
  first_seed: 0
  families: []
- name: tilted_tiles_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.5
    max_step_m: 0.0
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: tilted_tiles_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.875
    max_step_m: 0.0
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: tilted_tiles_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 4.375
    max_step_m: 0.0
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: stepped_tiles_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.0
    max_step_m: 0.001
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: stepped_tiles_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.0
    max_step_m: 0.002
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: stepped_tiles_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.0
    max_step_m: 0.00825
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: heightfield_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: heightfield
    amplitude_m: 0.001
    wavelength_m: 0.4
    resolution_m: 0.02
    ramp_m: 0.3
- name: heightfield_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: heightfield
    amplitude_m: 0.002
    wavelength_m: 0.4
    resolution_m: 0.02
    ramp_m: 0.3
- name: heightfield_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: heightfield
    amplitude_m: 0.012
    wavelength_m: 0.4
    resolution_m: 0.02
    ramp_m: 0.3
- name: push_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: push
    force_n: 60.0
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
- name: push_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: push
    force_n: 120.0
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
- name: push_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: push
    force_n: 148.5
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
- name: mass_errors_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: mass_errors
    added_mass_kg: 2.0
    com_offset_m: 0.01
    com_azimuth_deg: null
    inertia_fraction: 0.1
    sign: random
    body: torso
- name: mass_errors_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: mass_errors
    added_mass_kg: 8.0
    com_offset_m: 0.05
    com_azimuth_deg: null
    inertia_fraction: 0.4
    sign: random
    body: torso
- name: mass_errors_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: mass_errors
    added_mass_kg: 12.0
    com_offset_m: 0.08
    com_azimuth_deg: null
    inertia_fraction: 0.6
    sign: random
    body: torso
- name: drive_errors_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: drive_errors
    servo_lag_s: 0.05
    kp_scale: 0.8
    spread_fraction: 0.1
- name: drive_errors_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: drive_errors
    servo_lag_s: 0.08
    kp_scale: 0.8
    spread_fraction: 0.1
- name: drive_errors_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: drive_errors
    servo_lag_s: 0.115
    kp_scale: 1.0
    spread_fraction: 0.1
- name: landing_errors_mild
  level: mild
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: landing_errors
    position_m: 0.0015
    height_m: 0.0005
    tilt_deg: 0.25
    yaw_deg: 0.25
    ramp_start: 0.5
    ramp_end: 0.95
- name: landing_errors_hard
  level: hard
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: landing_errors
    position_m: 0.0025
    height_m: 0.001
    tilt_deg: 0.5
    yaw_deg: 0.5
    ramp_start: 0.5
    ramp_end: 0.95
- name: landing_errors_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 0
  families:
  - family: landing_errors
    position_m: 0.0135
    height_m: 0.00525
    tilt_deg: 2.625
    yaw_deg: 2.625
    ramp_start: 0.5
    ramp_end: 0.95
- name: combined_severe
  level: severe
  description: tiles 2.19 deg / 3.1 mm + 112.5 N push + 6.25 kg, 3.1 cm, 31 % torso
    error
  episodes: 6
  first_seed: 0
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 2.1875
    max_step_m: 0.003125
    tile_length_m: 0.25
    tile_width_m: 0.2
  - family: push
    force_n: 112.5
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
  - family: mass_errors
    added_mass_kg: 6.25
    com_offset_m: 0.03125
    com_azimuth_deg: null
    inertia_fraction: 0.3125
    sign: random
    body: torso
