# expect: complex_key.yaml:6:7: a key must be a string, got a list
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - [servo]: {frame: 3}
