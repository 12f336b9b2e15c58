# expect: two_keys_node.yaml:6:7: root/sequence[0]: a node is a one-key mapping {type: parameters}, got keys servo, frame
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo:
      frame: 3
