# expect: tag_mapping.yaml:6:14: YAML tag !!set is not supported: a tree file holds plain mappings, lists, strings, numbers, true/false and null
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: !!set {frame, object}
