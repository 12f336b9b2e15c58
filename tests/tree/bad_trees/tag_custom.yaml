# expect: tag_custom.yaml:4:7: YAML tag !servo is not supported: a tree file holds plain mappings, lists, strings, numbers, true/false and null
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root: !servo
  frame: 3
  object: cube_main
