# expect: missing_dataset.yaml:3:8: demo: dataset 'no_such_dataset' not found
fcbt_tree: 1
demo: {dataset: no_such_dataset}
root:
  wait: {ticks: 1}
