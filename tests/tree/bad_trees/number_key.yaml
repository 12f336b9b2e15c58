# expect: number_key.yaml:5:11: key 3 is not a string
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  servo: {3: frame}
