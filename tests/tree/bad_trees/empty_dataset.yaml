# expect: empty_dataset.yaml:3:1: demo: demo needs 'dataset' (a path relative to this file)
fcbt_tree: 1
demo: {dataset: ""}
root:
  wait: {ticks: 1}
