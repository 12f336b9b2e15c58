# expect: retry_zero.yaml:6:5: root/retry: attempts must be positive, got 0
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  retry:
    attempts: 0
    child: {wait: {ticks: 1}}
