# expect: track_range.yaml:6:26: root/sequence[0]/track: stop frame 10 is not after start frame 12
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - track: {start: 12, stop: 10}
