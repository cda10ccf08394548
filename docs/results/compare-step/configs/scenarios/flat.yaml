# Nominal: the model the plan was made for (flat floor, exact masses, ideal drives and landings).
name: flat
scenarios:
  - name: flat
    level: nominal
    description: "no disturbance: the reference walk"
    episodes: 6
    first_seed: 0
    families: []
