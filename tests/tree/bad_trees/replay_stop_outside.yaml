# expect: replay_stop_outside.yaml:6:26: root/sequence[0]/replay: stop frame 31 outside demo (0..30)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - replay: {start: 0, stop: 31}
