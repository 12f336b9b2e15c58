# expect: wrong_type_number.yaml:6:25: root/sequence[0]/servo: gain must be a number, got 'fast'
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3, gain: fast}
