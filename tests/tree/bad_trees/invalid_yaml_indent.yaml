# expect: invalid_yaml_indent.yaml:7:5: invalid YAML: expected <block end>, but found '<block sequence start>'
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  sequence:
      - wait: {ticks: 1}
    - wait: {ticks: 2}
