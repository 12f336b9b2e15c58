# expect: decorator_no_child.yaml:5:3: root/retry: retry needs a child
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  retry: {attempts: 3}
