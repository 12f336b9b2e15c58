# expect: wrong_version.yaml:2:1: fcbt_tree 7: this fcbt reads version 1
fcbt_tree: 7
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
