# expect: wrong_type_int.yaml:6:15: root/sequence[0]/servo: frame must be an integer, got 2.5
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 2.5}
