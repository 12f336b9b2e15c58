# expect: track_keyframes_choice.yaml:5:11: root/track: keyframes must be 'demo' or 'computed', got 'servo_keep'
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  track: {keyframes: servo_keep}
