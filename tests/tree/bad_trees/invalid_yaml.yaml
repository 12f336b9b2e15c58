# expect: invalid_yaml.yaml:7:1: invalid YAML: expected ',' or '}', but got '<stream end>' (while parsing a flow mapping from line 6)
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
    - servo: {frame: 3
