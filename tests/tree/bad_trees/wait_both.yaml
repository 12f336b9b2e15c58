# expect: wait_both.yaml:5:3: root/wait: wait needs exactly one of ticks and seconds
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {}
