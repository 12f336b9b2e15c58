# expect: bad_frame.yaml:7:15: root/sequence[1]/servo: frame 300 outside demo (0..30)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - focus: {object: cube_main}
    - servo: {frame: 300}
