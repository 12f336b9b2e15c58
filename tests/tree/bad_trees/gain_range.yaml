# expect: gain_range.yaml:6:25: root/sequence[0]/servo: gain must be in (0, 1], got 3.0
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3, gain: 3, object: cube_main}
