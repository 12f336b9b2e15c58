# expect: empty_children.yaml:5:3: root/sequence: children of sequence must be a non-empty list
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence: []
