# expect: bool_version.yaml:2:1: fcbt_tree true: this fcbt reads version 1
fcbt_tree: true
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
