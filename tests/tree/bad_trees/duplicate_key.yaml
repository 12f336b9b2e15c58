# expect: duplicate_key.yaml:7:5: duplicate key 'frame'
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  servo:
    frame: 3
    frame: 4
