# Where paper fails (issue 22, item 5): training.yaml's entries with every magnitude drawn in
# 0.8-1.25 x its severe level (training.yaml: 0-1.25 x), so that most episodes are ones where
# paper mode falls a third to two thirds of the time; pushes in 3-12 s as there. Its flat
# walk is kept (a factor means nothing to it), so the residual still learns to leave a walk
# alone. Evaluation seeds are never drawn here (episode seeds hashed from the env's seed).
# To train on it: `env: {disturbances: disturbances/training_severe.yaml}` in a train config.
name: training_severe
description: "training.yaml's entries at 0.8 to 1.25 x their severe levels"
include:
  - {file: training.yaml, scale: [0.8, 1.25]}
