name: validation
description: 'model selection only: families at mild/hard/severe-like magnitudes,
  seeds 5000+'
include: []
levels: []
scenarios:
- name: val_flat
  level: nominal
  description: ''
  episodes: 4
  first_seed: 5000
  families: []
- name: val_tilted_tiles_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.6
    max_step_m: 0.0
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: val_tilted_tiles_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 1.0
    max_step_m: 0.0
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: val_tilted_tiles_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 4.0625
    max_step_m: 0.0
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: val_stepped_tiles_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.0
    max_step_m: 0.0012
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: val_stepped_tiles_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.0
    max_step_m: 0.0025
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: val_stepped_tiles_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 0.0
    max_step_m: 0.0075
    tile_length_m: 0.25
    tile_width_m: 0.2
- name: val_heightfield_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: heightfield
    amplitude_m: 0.0012
    wavelength_m: 0.4
    resolution_m: 0.02
    ramp_m: 0.3
- name: val_heightfield_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: heightfield
    amplitude_m: 0.0025
    wavelength_m: 0.4
    resolution_m: 0.02
    ramp_m: 0.3
- name: val_heightfield_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: heightfield
    amplitude_m: 0.01125
    wavelength_m: 0.4
    resolution_m: 0.02
    ramp_m: 0.3
- name: val_push_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: push
    force_n: 70.0
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
- name: val_push_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: push
    force_n: 110.0
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
- name: val_push_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - family: push
    force_n: 154.0
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
- name: val_mass_errors_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: mass_errors
    added_mass_kg: 2.5
    com_offset_m: 0.015
    com_azimuth_deg: null
    inertia_fraction: 0.12
    sign: random
    body: torso
- name: val_mass_errors_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: mass_errors
    added_mass_kg: 7.0
    com_offset_m: 0.04
    com_azimuth_deg: null
    inertia_fraction: 0.35
    sign: random
    body: torso
- name: val_mass_errors_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - family: mass_errors
    added_mass_kg: 11.0
    com_offset_m: 0.07
    com_azimuth_deg: null
    inertia_fraction: 0.55
    sign: random
    body: torso
- name: val_drive_errors_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: drive_errors
    servo_lag_s: 0.04
    kp_scale: 0.85
    spread_fraction: 0.1
- name: val_drive_errors_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: drive_errors
    servo_lag_s: 0.075
    kp_scale: 0.85
    spread_fraction: 0.1
- name: val_drive_errors_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - family: drive_errors
    servo_lag_s: 0.12
    kp_scale: 1.0
    spread_fraction: 0.1
- name: val_landing_errors_mild
  level: mild
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: landing_errors
    position_m: 0.00175
    height_m: 0.0006
    tilt_deg: 0.3
    yaw_deg: 0.3
    ramp_start: 0.5
    ramp_end: 0.95
- name: val_landing_errors_hard
  level: hard
  description: ''
  episodes: 4
  first_seed: 5000
  families:
  - family: landing_errors
    position_m: 0.003
    height_m: 0.0012
    tilt_deg: 0.6
    yaw_deg: 0.6
    ramp_start: 0.5
    ramp_end: 0.95
- name: val_landing_errors_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - family: landing_errors
    position_m: 0.01275
    height_m: 0.004875
    tilt_deg: 2.4
    yaw_deg: 2.4
    ramp_start: 0.5
    ramp_end: 0.95
- name: val_combined_severe
  level: severe
  description: ''
  episodes: 6
  first_seed: 5000
  families:
  - start_x_m: 0.3
    length_m: 4.0
    width_m: 0.8
    y_centre_m: 0.0
    pad_m: 1.5
    family: tiles
    max_tilt_deg: 2.0
    max_step_m: 0.0028125
    tile_length_m: 0.25
    tile_width_m: 0.2
  - family: push
    force_n: 106.25
    duration_s: 0.1
    azimuth_deg: null
    start_s: null
    start_window_s:
    - 3.0
    - 12.0
    repeat_period_s: null
    body: torso
  - family: mass_errors
    added_mass_kg: 5.625
    com_offset_m: 0.028125
    com_azimuth_deg: null
    inertia_fraction: 0.275
    sign: random
    body: torso
