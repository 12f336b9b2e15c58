# expect: empty_dataset.yaml:3 demo: demo needs 'dataset' (a path relative to this file)
fcbt_tree: 1
demo: {dataset: ""}
root:
  wait: {ticks: 1}
