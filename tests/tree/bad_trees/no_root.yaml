# expect: no_root.yaml:2:1: no root node
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
