# expect: recursive_alias.yaml:4:7: recursive alias: the value anchored here contains itself
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root: &loop
  sequence:
    - wait: {ticks: 1}
    - *loop
