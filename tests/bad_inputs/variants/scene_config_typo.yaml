variant: scene_typo
task:
  scene:
    config: {distractors: 2, distractor_distanse: [0.07, 0.09]}
