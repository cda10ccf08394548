mode: hybrid
timesteps: 4096
n_envs: 2
ppo: {n_steps: 512, batch_size: 256, n_epochs: 2, use_sde: true, sde_sample_freq: 16, lr_schedule: linear}
validation: null
checkpoint_every_steps: 2048
truncate_after_push_s: 2.0
env:
  disturbances: disturbances/training_severe.yaml
  action: {groups: [foot, step, com]}
  observation:
    groups: [attitude, foot_wrenches, loading, phase, body_rate, last_action]
    privileged: [com_error, capture_point, push]
    history: 2
  reward: {capture: 0.5}
