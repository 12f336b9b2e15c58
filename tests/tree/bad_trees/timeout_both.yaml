# expect: timeout_both.yaml:6:5: root/timeout: timeout needs exactly one of ticks and seconds
fcbt_tree: 1
demo: {dataset: ../../../datasets/grasp}
root:
  timeout:
    ticks: 10
    seconds: 2.0
    child: {wait: {ticks: 1}}
