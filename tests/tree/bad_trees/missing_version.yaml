# expect: missing_version.yaml:2:1: missing 'fcbt_tree: 1' (the schema version)
demo: {dataset: ../../../datasets/grasp}
root:
  wait: {ticks: 1}
