# expect: negative_frame.yaml:6:16: root/sequence[0]/replay: start frame -1 outside demo (0..30)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - replay: {start: -1, stop: 5}
