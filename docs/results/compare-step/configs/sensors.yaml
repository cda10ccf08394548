# Sensor error models (envs/sensors.py, class SensorErrors). Every value here equals the
# embedded default; edit to override. Magnitudes are chosen for 2012-era hardware of the
# paper's kind; the paper itself gives none, so each line states its reasoning. The
# calibration the processing uses (gains, zero codes, 12-bit ADC) is estimation's
# FtsCalibration / ImuCalibration: FTS 0.25 N/code around code 2048; gyro 4e-4 rad/s per
# code (1 LSB = 0.023 deg/s, full scale +-0.82 rad/s); accelerometer 0.02 m/s^2 per code.
# SensorErrors.ideal() turns every error below off; the codes are then the exact rounded
# ADC codes of the true value (quantisation and ADC range are hardware and always stay).

errors:
  fts:
    # Strain-gauge gauge factor tolerance ~1% plus bonding position and beam section
    # tolerances ~2%: an uncalibrated channel gain is off by a few percent (1 sigma 3%).
    gain_error_std: 0.03
    # Bridge unbalance after the amplifier: a few mV/V residual -> tens of codes on a
    # 12-bit ADC (1 sigma 20 codes ~ 5 N per beam at 0.25 N/code); re-zeroed by calibration.
    zero_code_error_std: 20.0
    # Amplifier + ADC noise of a strain-gauge channel: about 1-2 LSB RMS on 12 bits.
    noise_codes: 1.5
    # F5: the gap between the central block and the sole closes under excessive vertical
    # load. Each vertical beam (channels 5-8) stops at overload_fz / 4 of compression; a
    # beam on the stop reads the ADC rail (signal conditioning matched to the stop), so the
    # processing flags it saturated. The stop must sit above normal walking: with the arms at
    # l = 0.04 m a centre of pressure near the sole's edge puts 350+ N on one vertical beam of
    # the 40 kg robot, so 1800 N (450 N per beam, ~4.6x body weight, 88% of the 512 N ADC
    # span of a channel) leaves walking unclipped and stops landings that hit much harder.
    overload_stop: true
    overload_fz: 1800.0
  gyro:
    # SPEC I4: the DUS gimbal turns by alpha = K w* and senses the rotor-axis rate.
    cross_axis: true
    # The gimbal frame cannot turn past alpha_max = 3.75 deg: the sensed rate clips at
    # +-omega_max = alpha_max/|K| ~ 0.60 rad/s (34 deg/s), SPEC I4.
    gimbal_stop: true
    # Residual scale error per channel and per sign of a potentiometer pick-off after a
    # turntable calibration (centre tap, I2): 0.5% (1 sigma), drawn per episode.
    scale_error_std: 0.005
    # Zero-rate output of a spring-restrained rate gyro with potentiometric pick-off:
    # ~1% of full scale, i.e. 0.3 deg/s = 0.005 rad/s (1 sigma), constant over an episode;
    # this is what I3 calibrates at rest.
    bias_std: 0.005
    # Slow zero drift (warm-up, temperature, spring relaxation): first-order Gauss-Markov,
    # stationary sigma = drift_rate_rw * sqrt(tau/2) = 8.5e-4 rad/s (0.05 deg/s, ~0.15% FS)
    # with tau = 100 s; starts at zero after the at-rest calibration. (drift_model:
    # random_walk instead integrates the drive without decay, sigma = drift_rate_rw*sqrt(t);
    # `biped ins-bench --sweep` runs both kinds at several levels.)
    drift_model: gauss_markov
    drift_rate_rw: 1.2e-4
    drift_tau_s: 100.0
    # Wiper noise of the potentiometer, 400 Hz excitation ripple and ADC noise:
    # 2e-4 rad/s/sqrt(Hz) (0.011 deg/s/sqrt(Hz), angle random walk ~0.7 deg/sqrt(h)); per
    # sample noise_density/sqrt(dt) = 0.002 rad/s (0.11 deg/s, ~5 LSB) at 100 Hz: the noisy
    # codes whose "fractional mean" I3 averages.
    noise_density: 2.0e-4
  accel:
    # Residual zero offset of a pendulous accelerometer after zeroing the codes (I1) plus
    # thermal zero shift: 2 mg (1 sigma). Sets a tilt floor of offset/g ~ 0.12 deg.
    offset_std: 0.02
    # Scale factor error after calibration: 0.5% (1 sigma).
    scale_error_std: 0.005
    # Noise: 0.02 m/s^2 RMS per sample at 100 Hz (~1 LSB at 0.02 m/s^2 per code).
    noise_std: 0.02
    # The sensor's own measuring range, +-2 g; the ADC span (+-4.2 g) is wider.
    range_m_s2: 19.62
