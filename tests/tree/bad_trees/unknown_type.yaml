# expect: unknown_type.yaml:6:7: root/sequence[0]/sevro: unknown node type 'sevro' (did you mean 'servo'?)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - sevro: {frame: 3}
